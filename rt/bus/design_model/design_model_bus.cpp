#include "rt/bus/design_model/design_model_bus.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <stdexcept>

#include "rt/control/planar_magnitude.hpp"
#include "rt/model/axial_model.hpp"
#include "rt/model/discretisation.hpp"
#include "rt/model/radial_model.hpp"

namespace rt::bus {

namespace {
constexpr std::uint16_t kSwitchOnDisabled = 0x0040;
constexpr std::uint16_t kReadyToSwitchOn = 0x0021;
constexpr std::uint16_t kSwitchedOn = 0x0023;
constexpr std::uint16_t kOperationEnabled = 0x0027;
}  // namespace

DesignModelBus::DesignModelBus(const DesignModelBusConfig& config) : config_(config) {
  if (config.substeps < 1 || config.substeps > 1000)
    throw std::invalid_argument("substeps = " + std::to_string(config.substeps) + ": must be in [1, 1000]");
  const auto& m = config.machine;
  const rt::model::RadialModel radial = rt::model::build_radial_model(m, 0.0);
  if (radial.continuous.a.rows() != 12) throw std::invalid_argument("radial model: expected 12 states");
  sub_dt_s_ = m.sample_time_s / config.substeps;
  rt::model::ContinuousStateSpace with_gravity;
  with_gravity.a = radial.continuous.a;
  with_gravity.b = Eigen::MatrixXd::Zero(12, 5);
  with_gravity.b.leftCols(4) = radial.continuous.b;
  // gravity as a unit input: ÿ_b,D and ÿ_b,ND (velocity states 9 and 11) get −g
  with_gravity.b(8 + 1, 4) = -m.gravity_m_per_s2;
  with_gravity.b(8 + 3, 4) = -m.gravity_m_per_s2;
  with_gravity.c = radial.continuous.c;
  const rt::model::DiscreteStateSpace d = rt::model::discretise_zoh(with_gravity, sub_dt_s_);
  phi_ = d.phi;
  gamma_ = d.gamma;
  c_ = radial.continuous.c;

  const rt::model::ContinuousStateSpace axial = rt::model::build_axial_model(m.axial);
  const rt::model::DiscreteStateSpace dz = rt::model::discretise_zoh(axial, sub_dt_s_);
  phi_z_ = dz.phi;
  gamma_z_ = dz.gamma;

  if (config.start_on_backup_bearings) {
    x_(4 + 1) = -m.backup_clearance_m;  // y_b,D
    x_(4 + 3) = -m.backup_clearance_m;  // y_b,ND
    z_(0) = -m.axial.clearance_m;
  }
  status_.fill(kSwitchOnDisabled);
}

void DesignModelBus::step_drive_state(std::size_t drive, std::uint16_t cw) {
  std::uint16_t& s = status_[drive];
  switch (cw) {
    case controlword::shutdown: s = kReadyToSwitchOn; break;
    case controlword::switch_on: s = (s == kReadyToSwitchOn || s == kSwitchedOn || s == kOperationEnabled) ? kSwitchedOn : s; break;
    case controlword::enable_operation: s = (s == kSwitchedOn || s == kOperationEnabled) ? kOperationEnabled : s; break;
    default: s = kSwitchOnDisabled; break;  // disable voltage, quick stop, fault reset
  }
}

BusStatus DesignModelBus::exchange(const ProcessOutputs& outputs, ProcessInputs& inputs) {
  for (std::size_t d = 0; d < kDriveCount; ++d) step_drive_state(d, outputs.drives[d].controlword);
  const double theta_e = config_.frame.offset_rad;  // the rotor does not turn
  const double limit = config_.machine.drive_current_limit_a;
  const std::size_t lev[2] = {static_cast<std::size_t>(DriveIndex::levitation_d),
                              static_cast<std::size_t>(DriveIndex::levitation_nd)};
  for (int e = 0; e < 2; ++e) {
    const auto& o = outputs.drives[lev[e]];
    rt::loop::XyPair xy{0.0, 0.0};
    if (status_[lev[e]] == kOperationEnabled)
      xy = rt::loop::dq_to_xy({milliamps_to_amps(o.current_ref_a_ma), milliamps_to_amps(o.current_ref_b_ma)}, theta_e);
    const double mag = rt::control::planar_magnitude(xy.x, xy.y);
    const double scale = mag > limit ? limit / mag : 1.0;
    i_ref_xy_(2 * e) = xy.x * scale;
    i_ref_xy_(2 * e + 1) = xy.y * scale;
  }
  const std::size_t ax = static_cast<std::size_t>(DriveIndex::axial);
  i_ref_axial_ = status_[ax] == kOperationEnabled
                     ? std::clamp(milliamps_to_amps(outputs.drives[ax].current_ref_a_ma), -config_.machine.axial.current_limit_a,
                                  config_.machine.axial.current_limit_a)
                     : 0.0;

  // inputs: the state now
  const Eigen::Vector4d y = c_ * x_;
  for (int i = 0; i < 4; ++i) inputs.sensors.position_nm[i] = metres_to_nanometres(y(i));
  inputs.sensors.position_nm[static_cast<int>(PositionChannel::z)] = metres_to_nanometres(z_(0));
  inputs.sensors.encoder_counts = 0;
  inputs.sensors.status = 0;
  for (std::size_t d = 0; d < kDriveCount; ++d) {
    inputs.drives[d].statusword = status_[d];
    inputs.drives[d].error_code = 0;
    inputs.drives[d].current_a_ma = 0;
    inputs.drives[d].current_b_ma = 0;
  }
  for (int e = 0; e < 2; ++e) {
    const rt::loop::DqPair dq = rt::loop::xy_to_dq({x_(2 * e), x_(2 * e + 1)}, theta_e);
    inputs.drives[lev[e]].current_a_ma = amps_to_milliamps(dq.d);
    inputs.drives[lev[e]].current_b_ma = amps_to_milliamps(dq.q);
  }
  inputs.drives[ax].current_a_ma = amps_to_milliamps(i_ref_axial_);
  return BusStatus::ok;
}

void DesignModelBus::enforce_stops() {
  const double c = config_.machine.backup_clearance_m;
  for (int e = 0; e < 2; ++e) {
    const int px = 4 + 2 * e, py = px + 1, vx = 8 + 2 * e, vy = vx + 1;
    const double r = rt::control::planar_magnitude(x_(px), x_(py));
    if (r > c) {
      const double nx = x_(px) / r, ny = x_(py) / r;
      x_(px) = nx * c;
      x_(py) = ny * c;
      const double vn = x_(vx) * nx + x_(vy) * ny;
      if (vn > 0.0) {
        x_(vx) -= vn * nx;
        x_(vy) -= vn * ny;
      }
    }
  }
  const double cz = config_.machine.axial.clearance_m;
  if (z_(0) > cz) {
    z_(0) = cz;
    if (z_(1) > 0.0) z_(1) = 0.0;
  } else if (z_(0) < -cz) {
    z_(0) = -cz;
    if (z_(1) < 0.0) z_(1) = 0.0;
  }
}

void DesignModelBus::advance_virtual_time(double dt_s) {
  const int n = static_cast<int>(std::lround(dt_s / sub_dt_s_));
  Eigen::Matrix<double, 5, 1> u;
  u.head<4>() = i_ref_xy_;
  u(4) = 1.0;
  for (int k = 0; k < n; ++k) {
    x_ = phi_ * x_ + gamma_ * u;
    z_ = phi_z_ * z_ + gamma_z_ * i_ref_axial_;
    enforce_stops();
  }
  time_s_ += dt_s;
}

}  // namespace rt::bus
