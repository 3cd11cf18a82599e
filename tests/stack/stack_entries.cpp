// Entry points whose stack scripts/check_stack.sh bounds (issue 11, item 4). Each is a
// non-inlined extern "C" function as an autopilot task would call the library: the
// report a set_params returns and the command a step produces live in these frames, so
// the peak the check computes from here down is what the task's stack must hold.
#include <quavctl/cascade.hpp>

#include <new>

using namespace quavctl;

#define QUAV_ENTRY extern "C" __attribute__((noinline, used))

QUAV_ENTRY unsigned quav_stack_set_params_f(CascadeControllerf& c, const CascadeParamsf& p) {
  const ValidationReport r = c.set_params(p);
  return unsigned(r.size() + r.dropped());
}
QUAV_ENTRY unsigned quav_stack_set_params_d(CascadeControllerd& c, const CascadeParamsd& p) {
  const ValidationReport r = c.set_params(p);
  return unsigned(r.size() + r.dropped());
}
QUAV_ENTRY unsigned quav_stack_validate_f(const CascadeParamsf& p) {
  const ValidationReport r = p.validate();
  return unsigned(r.size() + r.dropped());
}
QUAV_ENTRY unsigned quav_stack_validate_d(const CascadeParamsd& p) {
  const ValidationReport r = p.validate();
  return unsigned(r.size() + r.dropped());
}
/// One full step in float; U1..U4 and the flags are copied out (the rest stays in the controller).
QUAV_ENTRY std::uint32_t quav_stack_step_f(CascadeControllerf& c, const CascadeControllerf::State& x,
                                           const Referencef& r, float dt, float* u) {
  const CascadeOutput<float>& o = c.step(x, r, dt);
  for (int i = 0; i < 4; ++i) u[i] = o.u[i];
  return o.flags;
}
QUAV_ENTRY std::uint32_t quav_stack_output_f(CascadeControllerf& c, const CascadeControllerf::State& x,
                                             const Referencef& r, float dt, float* u) {
  const CascadeOutput<float>& o = c.output(x, r, dt);
  for (int i = 0; i < 4; ++i) u[i] = o.u[i];
  return o.flags;
}
QUAV_ENTRY std::uint32_t quav_stack_update_f(CascadeControllerf& c) { return c.update(); }
QUAV_ENTRY std::uint32_t quav_stack_step_lean_f(CascadeControllerf& c, const CascadeControllerf::State& x,
                                                const Referencef& r, float dt, float* u) {
  const LeanOutput<float>& o = c.step_lean(x, r, dt);
  for (int i = 0; i < 4; ++i) u[i] = o.u[i];
  return o.flags;
}
/// Construction in place (an autopilot module constructs its controller on its task's stack
/// or in static storage): the default parameters are resolved where they live, no
/// 900-byte parameter temporary (the constructor's frame was 1,024 B on a Cortex-M4F).
QUAV_ENTRY void quav_stack_construct_f(void* where) { ::new (where) ArsmcCascadeController<float>(); }
QUAV_ENTRY void quav_stack_construct_d(void* where) { ::new (where) ArsmcCascadeController<double>(); }
