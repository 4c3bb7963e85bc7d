// Both excitation methods as the loop's excitation hook plays them (IdentificationSession::add, on
// the cycle): a whole run on a static 4×4 plant with one cycle of delay under static feedback,
// without a heap allocation in any hooked cycle (the off-cycle `service()` between cycles may
// allocate), every planned record published, and the session's peak current and displacement equal
// to what this harness saw leave and enter the hook.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "rt/excite/multisine_plan.hpp"
#include "rt/excite/stepped_sine.hpp"
#include "rt/ident/excitation_session.hpp"
#include "tests/support/allocation_counter.hpp"

using namespace rt;

namespace {

struct HookRun {
  std::size_t hook_allocations = 0;
  std::uint64_t cycles = 0;
  double peak_current_a = 0.0, peak_displacement_m = 0.0;
};

/// y[n] = G0·u[n−1], u_c[n] = −K0·y[n]; the session adds its excitation to u_c in the hook.
HookRun run_hooked(ident::IdentificationSession& session, std::uint64_t max_cycles) {
  Eigen::Matrix4d g0;
  g0 << 1.0, 0.2, 0.1, 0.0, 0.1, 1.0, 0.0, 0.1, 0.2, 0.0, 1.0, 0.3, 0.0, 0.1, 0.2, 1.0;
  g0 *= 20e-6;
  const Eigen::Matrix4d k0 = 5e3 * Eigen::Matrix4d::Identity();
  HookRun out;
  Eigen::Vector4d u_prev = Eigen::Vector4d::Zero();
  session.start();
  while ((session.status() == excite::RunStatus::running || out.cycles == 0) && out.cycles < max_cycles) {
    loop::ExcitationContext ctx;
    ctx.cycle = out.cycles;
    ctx.time_s = static_cast<double>(out.cycles) * 50e-6;
    const Eigen::Vector4d y = g0 * u_prev;
    ctx.position_m = y;
    control::RadialVector radial = -k0 * y;
    ctx.current_ref_a = radial;
    double axial = 0.0;
    const std::size_t before = test_support::allocations_so_far();
    session.add(ctx, radial, axial);
    out.hook_allocations += test_support::allocations_so_far() - before;
    for (int i = 0; i < 4; ++i) {
      u_prev(i) = radial(i);
      out.peak_current_a = std::max(out.peak_current_a, std::abs(radial(i)));
      out.peak_displacement_m = std::max(out.peak_displacement_m, std::abs(y(i)));
    }
    ++out.cycles;
    session.service();
  }
  session.service();
  return out;
}

/// The run completed on the hook without allocating, and published every planned record.
void expect_whole_run_without_allocation(ident::IdentificationSession& session, std::uint32_t planned) {
  const HookRun run = run_hooked(session, 400'000);
  ASSERT_EQ(session.status(), excite::RunStatus::completed);
  EXPECT_EQ(run.hook_allocations, 0u);
  EXPECT_EQ(session.records_planned(), planned);
  EXPECT_EQ(session.records_published(), planned);
  EXPECT_EQ(session.peak_current_a(), run.peak_current_a);
  EXPECT_EQ(session.peak_displacement_m(), run.peak_displacement_m);
  EXPECT_GT(run.peak_current_a, 0.0);
}

}  // namespace

TEST(ExcitationSession, MultisineRunsOnTheHookWithoutAllocating) {
  excite::MultisinePlan p;
  p.f_min_hz = 20.0;
  p.f_max_hz = 2000.0;
  p.points = 12;
  p.period_s = 0.05;
  p.settle_s = 0.01;
  p.ramp_s = 0.002;
  const excite::MultisineSchedule schedule = excite::compile_multisine_plan(p, 50e-6);
  const test_support::AllocationCounter construction;
  ident::MultisineSession session(schedule);
  EXPECT_GT(construction.count(), 0u);   // the recording and the tables, off the cycle: the counter is live
  EXPECT_EQ(session.method(), ident::ExcitationMethod::multisine);
  // one record per excited line and orthogonal block
  expect_whole_run_without_allocation(session, static_cast<std::uint32_t>(schedule.line_count() * 4));
}

TEST(ExcitationSession, SteppedSineRunsOnTheHookWithoutAllocating) {
  excite::SteppedSinePlan p;
  p.inputs = {excite::ExcitationInput::x_d, excite::ExcitationInput::y_nd};
  p.f_min_hz = 20.0;
  p.f_max_hz = 700.0;
  p.points = 6;
  p.settle_min_s = 0.005;
  p.block_min_s = 0.005;
  ident::SteppedSineSession session(excite::compile_plan(p, 50e-6));
  EXPECT_EQ(session.method(), ident::ExcitationMethod::stepped_sine);
  expect_whole_run_without_allocation(session, 12u);   // 6 points × 2 inputs
}
