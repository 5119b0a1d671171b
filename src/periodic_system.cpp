#include "rotorsens/periodic_system.hpp"

#include <algorithm>
#include <sstream>

namespace rotorsens {
namespace {
std::string unknownMessage(const std::string& name, const std::vector<std::string>& known) {
  std::ostringstream out;
  out << "unknown parameter '" << name << "'; this model has:";
  for (const auto& k : known) out << ' ' << k;
  return out.str();
}
}  // namespace

UnknownParameterError::UnknownParameterError(const std::string& name,
                                             const std::vector<std::string>& known)
    : std::invalid_argument(unknownMessage(name, known)), name_(name) {}

bool PeriodicSystem::participationCoordinates(double, Matrix&) const { return false; }

std::string PeriodicSystem::modeLabel(const Vector& participation) const {
  Eigen::Index largest = 0;
  participation.maxCoeff(&largest);
  return stateNames()[largest];
}

std::vector<std::string> PeriodicSystem::modeLabels(const std::vector<Vector>& participations,
                                                   const std::vector<int>& partner) const {
  std::vector<std::string> labels;
  for (size_t k = 0; k < participations.size(); ++k) {
    // A complex-conjugate pair has one participation (|ū| = |u|) and is labelled by both members'
    // sum, so that round-off cannot split it between two near-equal shares (the cyclic cos and sin
    // flap at ν_β = 1, 0.5 each). Any other mode, a real root in particular, by its own: the
    // partner of a real root is merely the adjacent real root of its sign, and the hover rotor's
    // −0.0256 (72% body pitch) was labelled "cyclic flap (cos)" by the −0.511 beside it.
    const int other = partner[k];
    const bool conjugate = other >= 0 && (participations[k] - participations[other]).lpNorm<Eigen::Infinity>() <= 1e-9;
    labels.push_back(modeLabel(conjugate ? Vector(participations[k] + participations[other]) : participations[k]));
  }
  return labels;
}

std::vector<std::string> PeriodicSystem::possibleModeLabels() const { return stateNames(); }

std::vector<int> PeriodicSystem::labelStates(const std::string&) const { return {}; }

void requireDerivativeCapacity(int count, const char* what) {
  if (count > kMaxDerivativeDirections)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(count) +
                                " derivative directions requested, at most " +
                                std::to_string(kMaxDerivativeDirections) + " at once");
}

double PeriodicSystem::parameterScale(const std::string&) const { return 1.0; }

int indexOf(const std::vector<std::string>& known, const std::string& name) {
  const auto it = std::find(known.begin(), known.end(), name);
  return it == known.end() ? -1 : static_cast<int>(it - known.begin());
}

ParameterSelection selectParameters(const PeriodicSystem& system,
                                    const std::vector<std::string>& names) {
  const auto known = system.parameterNames();
  ParameterSelection selection;
  for (const auto& name : names) {
    const int index = indexOf(known, name);
    if (index < 0) throw UnknownParameterError(name, known);
    selection.names.push_back(name);
    selection.indices.push_back(index);
  }
  return selection;
}

}  // namespace rotorsens
