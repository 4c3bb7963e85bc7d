#include "rt/model/axial_model.hpp"

#include <stdexcept>

namespace rt::model {

ContinuousStateSpace build_axial_model(const AxialBearingParameters& axial) {
  MachineParameters probe;  // validate the axial block with the shared validator
  probe.axial = axial;
  for (const auto& issue : validate_machine_parameters(probe)) {
    if (issue.field.rfind("axial.", 0) == 0) {
      throw std::invalid_argument("axial parameters: " + describe_issues({issue}));
    }
  }
  ContinuousStateSpace ss;
  ss.a = Eigen::MatrixXd::Zero(2, 2);
  ss.a(0, 1) = 1.0;
  ss.a(1, 0) = axial.position_stiffness_n_per_m / axial.mass_kg;
  ss.b = Eigen::MatrixXd::Zero(2, 1);
  ss.b(1, 0) = axial.current_stiffness_n_per_a / axial.mass_kg;
  ss.c = Eigen::MatrixXd::Zero(1, 2);
  ss.c(0, 0) = 1.0;
  return ss;
}

}  // namespace rt::model
