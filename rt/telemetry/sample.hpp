#pragma once
/// @file
/// One full-rate telemetry sample of the realtime loop (one per 50 µs cycle) and its channel table.
///
/// The sample is a trivially copyable struct so it can travel through lock-free rings by value.
/// Every channel carries its SI unit in its name; `kChannels` lists them (name, unit, offset) for
/// consumers that serialise samples generically (WebSocket streams, database chunks, exports).

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace rt::telemetry {

/// Flags bits of `Sample::flags`.
namespace flag {
inline constexpr std::uint32_t saturated = 1u << 0;         ///< a radial current reference hit the drive limit
inline constexpr std::uint32_t backup_contact = 1u << 1;    ///< rotor at / beyond the backup-bearing clearance
inline constexpr std::uint32_t overrun = 1u << 2;           ///< this cycle started late by more than one period
inline constexpr std::uint32_t late_wakeup = 1u << 3;       ///< wake-up later than the late threshold
inline constexpr std::uint32_t bus_error = 1u << 4;         ///< the bus exchange did not return ok
inline constexpr std::uint32_t tripped = 1u << 5;           ///< the supervisor has tripped
inline constexpr std::uint32_t excitation_active = 1u << 6; ///< an excitation hook added a signal
inline constexpr std::uint32_t gain_switch = 1u << 7;       ///< a gain set was swapped at this cycle boundary
}  // namespace flag

/// One cycle of the loop. Per-end arrays are indexed [0] = D end, [1] = ND end; dq pairs [0] = d, [1] = q.
struct Sample {
  double time_s = 0.0;                                  ///< loop time since start (virtual or wall), s
  std::uint64_t cycle = 0;                              ///< cycle counter since start
  std::array<double, 4> position_m{};                   ///< sensors x_D, y_D, x_ND, y_ND, m
  double axial_position_m = 0.0;                        ///< axial sensor z, m
  double rotor_angle_rad = 0.0;                         ///< encoder angle in [0, 2π), rad
  double speed_rad_s = 0.0;                             ///< filtered mechanical speed, rad/s
  std::array<std::array<double, 2>, 2> current_ref_dq_a{};   ///< levitation current reference per end (d, q), A
  std::array<std::array<double, 2>, 2> current_meas_dq_a{};  ///< measured levitation current per end (d, q), A
  double axial_current_ref_a = 0.0;                     ///< axial bearing current reference, A
  double axial_current_meas_a = 0.0;                    ///< measured axial current, A
  double torque_current_ref_q_a = 0.0;                  ///< D-end torque drive q-current reference, A
  std::array<double, 4> reference_m{};                  ///< radial position reference at the sensors, m
  std::uint8_t state = 0;                               ///< rt::control::RigState as integer
  std::uint32_t flags = 0;                              ///< bit set of `flag::*`
};
static_assert(std::is_trivially_copyable_v<Sample>);

/// Kind of a channel's storage in `Sample`.
enum class ChannelType : std::uint8_t { f64, u64, u32, u8 };

/// Describes one scalar channel of `Sample`.
struct Channel {
  const char* name;     ///< stable snake_case name with unit suffix
  const char* unit;     ///< SI unit ("" for dimensionless)
  std::size_t offset;   ///< byte offset in Sample
  ChannelType type;
};

/// Number of scalar channels in a Sample.
inline constexpr std::size_t kChannelCount = 26;

/// The channel table (stable order; consumers may rely on it).
const std::array<Channel, kChannelCount>& channels();

/// Reads channel `index` of `sample` as double (integers converted).
double channel_value(const Sample& sample, std::size_t index);

}  // namespace rt::telemetry
