#include "rotorsens/design/design_problem.hpp"

#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace rotorsens::design {
namespace {

class PeriodicDesignModel final : public DesignModel {
 public:
  explicit PeriodicDesignModel(std::unique_ptr<PeriodicSystem> base) : base_(std::move(base)) {}
  std::unique_ptr<PeriodicSystem> build(const std::vector<std::pair<std::string, double>>& values, int,
                                        std::string*) override {
    auto system = base_->clone();
    for (const auto& [name, value] : values) system->setParameter(name, value);
    return system;
  }
  bool isTrimmed() const override { return false; }
  std::vector<std::string> parameterNames() const override { return base_->parameterNames(); }
  std::vector<std::string> possibleModeLabels() const override { return base_->possibleModeLabels(); }
  double parameter(const std::string& name) const override { return base_->parameter(name); }
  std::unique_ptr<DesignModel> clone() const override {
    return std::make_unique<PeriodicDesignModel>(base_->clone());
  }

 private:
  std::unique_ptr<PeriodicSystem> base_;
};

class RotorDesignModel final : public DesignModel {
 public:
  RotorDesignModel(const trim::RotorParameters& base, const trim::TrimOptions& options)
      : base_(base), options_(options) {}
  std::unique_ptr<PeriodicSystem> build(const std::vector<std::pair<std::string, double>>& values, int condition,
                                        std::string* failure) override {
    trim::RotorParameters p = base_;
    for (const auto& [name, value] : values) trim::setRotorParameter(p, name, value);
    if (static_cast<int>(warm_.size()) <= condition) warm_.resize(condition + 1);
    const auto* start = warm_[condition] ? &*warm_[condition] : nullptr;
    trim::TrimResult result = trim::trimRotor(p, options_, start);
    if (!result.converged && start) result = trim::trimRotor(p, options_, nullptr);  // retry cold
    failed_trim_.reset();
    if (!result.converged) {
      if (failure) *failure = "trim did not converge: " + result.reason;
      failed_trim_ = std::move(result);
      return nullptr;
    }
    warm_[condition] = result.unknowns;
    return std::make_unique<trim::TrimmedBladeSystem>(p, options_, std::move(result));
  }
  bool isTrimmed() const override { return true; }
  void buildForDifferencing() override { options_ = trim::differencingTrimOptions(options_); }
  const trim::TrimResult* failedTrim() const override { return failed_trim_ ? &*failed_trim_ : nullptr; }
  Vector warmStart(int condition) const override {
    if (condition >= static_cast<int>(warm_.size()) || !warm_[condition]) return {};
    return *warm_[condition];
  }
  void setWarmStart(int condition, const Vector& unknowns) override {
    if (static_cast<int>(warm_.size()) <= condition) warm_.resize(condition + 1);
    if (unknowns.size() == trim::kUnknowns) warm_[condition] = unknowns;
    else warm_[condition].reset();
  }
  std::vector<std::string> parameterNames() const override { return trim::rotorParameterNames(); }
  std::vector<std::string> possibleModeLabels() const override { return trim::bladeModeLabels(); }
  double parameter(const std::string& name) const override { return trim::rotorParameter(base_, name); }
  std::unique_ptr<DesignModel> clone() const override { return std::make_unique<RotorDesignModel>(*this); }

 private:
  trim::RotorParameters base_;
  trim::TrimOptions options_;
  std::vector<std::optional<Eigen::Matrix<double, trim::kUnknowns, 1>>> warm_;
  std::optional<trim::TrimResult> failed_trim_;
};

}  // namespace

std::unique_ptr<DesignModel> makePeriodicDesignModel(std::unique_ptr<PeriodicSystem> base) {
  return std::make_unique<PeriodicDesignModel>(std::move(base));
}

std::unique_ptr<DesignModel> makeRotorDesignModel(const trim::RotorParameters& base, const trim::TrimOptions& trim) {
  return std::make_unique<RotorDesignModel>(base, trim);
}

}  // namespace rotorsens::design
