#include "rotorsens/model_registry.hpp"

#include <cmath>

#include "rotorsens/models/constant_oscillators.hpp"
#include "rotorsens/models/flapping_blade.hpp"
#include "rotorsens/models/rotor_body_hover.hpp"

namespace rotorsens {

namespace models {
namespace {
// Labels from where the periodic eigenvector lives: the rotor (blade flap) or the body.
const char* const kMultibladeFlapNames[] = {"collective flap", "cyclic flap (cos)", "cyclic flap (sin)"};

std::string rotorBodyLabel(const Vector& participation, const char* const* blade_names) {
  const double roll = participation(3) + participation(8);
  const double pitch = participation(4) + participation(9);
  double flap[3];
  for (int b = 0; b < 3; ++b) flap[b] = participation(b) + participation(5 + b);
  const double rotor = flap[0] + flap[1] + flap[2];
  if (rotor >= roll && rotor >= pitch) {
    int largest = 0;
    for (int b = 1; b < 3; ++b)
      if (flap[b] > flap[largest]) largest = b;
    return blade_names ? blade_names[largest] : "rotor flap";
  }
  return roll >= pitch ? "body roll" : "body pitch";
}
}  // namespace

void RotorBodyHover::participationCoordinates(double psi, Matrix& L) {
  L = Matrix::Zero(kDimension, kDimension);
  const int rate = kDofs;  // offset of the rates in the state
  for (int m = 0; m < kBlades; ++m) {
    const double psi_m = psi + kTwoPi * (m + 1) / kBlades;  // as in structuralMatrices
    const double c = 2.0 * std::cos(psi_m) / kBlades, s = 2.0 * std::sin(psi_m) / kBlades;
    L(0, m) = 1.0 / kBlades;
    L(1, m) = c;
    L(2, m) = s;
    L(rate + 0, rate + m) = 1.0 / kBlades;
    L(rate + 1, rate + m) = c;  // d(β₁c)/dψ = (2/N) Σ (β̇_m cos ψ_m − β_m sin ψ_m)
    L(rate + 1, m) = -s;
    L(rate + 2, rate + m) = s;  // d(β₁s)/dψ = (2/N) Σ (β̇_m sin ψ_m + β_m cos ψ_m)
    L(rate + 2, m) = c;
  }
  for (int body : {3, 4}) L(body, body) = L(rate + body, rate + body) = 1.0;
}

std::string RotorBodyHover::modeLabel(const Vector& participation) {
  return rotorBodyLabel(participation, nullptr);
}

std::vector<std::string> RotorBodyHover::modeLabelNames() { return {"rotor flap", "body roll", "body pitch"}; }

std::string RotorBodyHoverMultiblade::modeLabel(const Vector& participation) {
  return rotorBodyLabel(participation, kMultibladeFlapNames);
}

std::vector<std::string> RotorBodyHoverMultiblade::modeLabelNames() {
  return {kMultibladeFlapNames[0], kMultibladeFlapNames[1], kMultibladeFlapNames[2], "body roll", "body pitch"};
}
}  // namespace models

std::vector<std::string> periodicModelNames() {
  return {"rotor_body_hover", "rotor_body_hover_multiblade", "flapping_blade",
          "constant_oscillators"};
}

std::unique_ptr<PeriodicSystem> makePeriodicModel(const std::string& name) {
  if (name == "rotor_body_hover") return std::make_unique<AutoDiffSystem<models::RotorBodyHover>>();
  if (name == "rotor_body_hover_multiblade")
    return std::make_unique<AutoDiffSystem<models::RotorBodyHoverMultiblade>>();
  if (name == "flapping_blade") return std::make_unique<AutoDiffSystem<models::FlappingBlade>>();
  if (name == "constant_oscillators")
    return std::make_unique<AutoDiffSystem<models::ConstantOscillators>>();
  return nullptr;
}

}  // namespace rotorsens
