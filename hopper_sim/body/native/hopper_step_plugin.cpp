// The per-step forces of the hopper inside PyBullet's own step: a PyBullet plugin.
//
// It computes, before every physics step (PyBullet's pre-tick callback), exactly what
// HopperPhysics's Python step computes (hopper_sim/body/physics.py, the reference):
//   - the ground contact of Eqs. 2-7 at G1..G4 (Table 2), summed into one wrench at the
//     foot's centre of mass, each point's tangential spring anchored at its touchdown;
//   - the beam's spring joints, tau = -k q - c qdot (Table 1 springs).
// Same state, same operations in the same order, in double precision and without fused
// multiply-adds (built with -ffp-contract=off): the two paths give bit-identical
// trajectories (tested). What it saves is Python: ~8 PyBullet calls and the arithmetic
// of a step, about two thirds of the step's time.
//
// The calls go through PyBullet's own C API (PhysicsClientC_API.h), served in process by
// the same physics server; the library links against the installed pybullet module so
// that those symbols are the ones PyBullet itself runs.
//
// Commands (executePluginCommand, ints[0]):
//   1 configure: ints [1, body, n, q_index_1, u_index_1, ..., q_index_n, u_index_n,
//                      then n + 19 doubles, each as two ints holding its 64 bits:
//                      k_1..k_n (N m/rad), c (N m s/rad), kx, ky, kz (N/m),
//                      dx, dy, dz (N s/m), G1..G4 relative to the foot's COM (m, 12)]
//                (PyBullet passes plugin floats as 32-bit floats: not precise enough
//                for bit-identical steps, so the doubles travel as their bits.)
//   2 enable:    ints [2, 0|1]  (a configured plugin starts disabled)
//   3 ticks:     returns the number of steps it applied forces to (modulo 2^31)
// Returns 0 on success, a negative number for a malformed command.

#include "plugins/b3PluginAPI.h"
#include "plugins/b3PluginContext.h"

#include <cstdint>
#include <cstring>
#include <new>

namespace {

constexpr int kMaxSprings = 16;
constexpr int kPoints = 4;

enum Command { kConfigure = 1, kEnable = 2, kTicks = 3 };

struct HopperStep {
  bool configured = false;
  bool enabled = false;
  int body = -1;
  int n_springs = 0;
  int q_index[kMaxSprings] = {};
  int u_index[kMaxSprings] = {};
  double k[kMaxSprings] = {};
  double damping = 0.0;
  double kx = 0.0, ky = 0.0, kz = 0.0, dx = 0.0, dy = 0.0, dz = 0.0;
  double g[kPoints][3] = {};
  bool in_contact[kPoints] = {};
  double anchor_x[kPoints] = {}, anchor_y[kPoints] = {};
  int max_q = 6, max_u = 5;  // the largest state indices used
  long long ticks = 0;

  void reset_contact() {
    for (int i = 0; i < kPoints; ++i) {
      in_contact[i] = false;
      anchor_x[i] = anchor_y[i] = 0.0;
    }
  }
};

constexpr int kDoubles = 1 + 6 + 3 * kPoints;  // besides the n spring constants

double double_from_bits(const int* two) {
  const uint64_t bits = (static_cast<uint64_t>(static_cast<uint32_t>(two[1])) << 32) |
                        static_cast<uint32_t>(two[0]);
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

int configure(HopperStep* s, const b3PluginArguments* a) {
  if (a->m_numInts < 3) return -2;
  const int n = a->m_ints[2];
  if (n < 0 || n > kMaxSprings || a->m_numInts != 3 + 2 * n + 2 * (n + kDoubles)) return -3;
  double f_all[kMaxSprings + kDoubles];
  for (int i = 0; i < n + kDoubles; ++i)
    f_all[i] = double_from_bits(a->m_ints + 3 + 2 * n + 2 * i);
  s->body = a->m_ints[1];
  s->n_springs = n;
  s->max_q = 6, s->max_u = 5;
  const double* f = f_all;
  for (int j = 0; j < n; ++j) {
    s->q_index[j] = a->m_ints[3 + 2 * j];
    s->u_index[j] = a->m_ints[4 + 2 * j];
    s->k[j] = f[j];
    if (s->q_index[j] > s->max_q) s->max_q = s->q_index[j];
    if (s->u_index[j] > s->max_u) s->max_u = s->u_index[j];
  }
  f += n;
  s->damping = f[0];
  s->kx = f[1], s->ky = f[2], s->kz = f[3];
  s->dx = f[4], s->dy = f[5], s->dz = f[6];
  for (int i = 0; i < kPoints; ++i)
    for (int c = 0; c < 3; ++c) s->g[i][c] = f[7 + 3 * i + c];
  s->reset_contact();
  s->configured = true;
  s->enabled = false;
  s->ticks = 0;
  return 0;
}

// GroundContact.force of hopper_sim/body/contact.py, point i.
void contact_force(HopperStep* s, int i, double x, double y, double z, double vx, double vy,
                   double vz, double out[3]) {
  if (z > 0.0) {
    s->in_contact[i] = false;
    out[0] = out[1] = out[2] = 0.0;
    return;
  }
  if (!s->in_contact[i]) {
    s->in_contact[i] = true;
    s->anchor_x[i] = x;
    s->anchor_y[i] = y;
  }
  out[0] = -s->kx * (x - s->anchor_x[i]) - s->dx * vx;
  out[1] = -s->ky * (y - s->anchor_y[i]) - s->dy * vy;
  const double fz = -s->kz * z - s->dz * vz;
  out[2] = fz > 0.0 ? fz : 0.0;
}

// The contact wrench (force, torque) at the foot's COM from its pose q[0..6] and
// velocity u[0..5]; returns false when no point touches the ground.
bool contact_wrench(HopperStep* s, const double* q, const double* u, double force[3],
                    double torque[3]) {
  const double px = q[0], py = q[1], pz = q[2];
  // pybullet's getMatrixFromQuaternion, operation for operation.
  const double qx = q[3], qy = q[4], qz = q[5], qw = q[6];
  const double d = qx * qx + qy * qy + qz * qz + qw * qw;
  const double sc = 2.0 / d;
  const double xs = qx * sc, ys = qy * sc, zs = qz * sc;
  const double wx_ = qw * xs, wy_ = qw * ys, wz_ = qw * zs;
  const double xx = qx * xs, xy = qx * ys, xz = qx * zs;
  const double yy = qy * ys, yz = qy * zs, zz = qz * zs;
  const double r00 = 1.0 - (yy + zz), r01 = xy - wz_, r02 = xz + wy_;
  const double r10 = xy + wz_, r11 = 1.0 - (xx + zz), r12 = yz - wx_;
  const double r20 = xz - wy_, r21 = yz + wx_, r22 = 1.0 - (xx + yy);
  const double vx = u[0], vy = u[1], vz = u[2], wx = u[3], wy = u[4], wz = u[5];
  double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
  for (int i = 0; i < kPoints; ++i) {
    const double gx = s->g[i][0], gy = s->g[i][1], gz = s->g[i][2];
    const double rx = r00 * gx + r01 * gy + r02 * gz;
    const double ry = r10 * gx + r11 * gy + r12 * gz;
    const double rz = r20 * gx + r21 * gy + r22 * gz;
    double a[3];
    contact_force(s, i, px + rx, py + ry, pz + rz, vx + wy * rz - wz * ry,
                  vy + wz * rx - wx * rz, vz + wx * ry - wy * rx, a);
    fx += a[0];
    fy += a[1];
    fz += a[2];
    tx += ry * a[2] - rz * a[1];
    ty += rz * a[0] - rx * a[2];
    tz += rx * a[1] - ry * a[0];
  }
  force[0] = fx, force[1] = fy, force[2] = fz;
  torque[0] = tx, torque[1] = ty, torque[2] = tz;
  return fx != 0.0 || fy != 0.0 || fz != 0.0;
}

// One step's forces from the state the server holds now.
void apply_forces(HopperStep* s, b3PhysicsClientHandle client) {
  b3SharedMemoryStatusHandle status =
      b3SubmitClientCommandAndWaitStatus(client, b3RequestActualStateCommandInit(client, s->body));
  const double* q = nullptr;
  const double* u = nullptr;
  int n_q = 0, n_u = 0;
  if (!b3GetStatusActualState(status, nullptr, &n_q, &n_u, nullptr, &q, &u, nullptr)) return;
  if (n_q <= s->max_q || n_u <= s->max_u) return;  // not the configured body
  // Everything is computed before the next command reuses the status buffer q, u live in.
  double force[3], torque[3], tau[kMaxSprings];
  const bool touching = contact_wrench(s, q, u, force, torque);
  for (int j = 0; j < s->n_springs; ++j)
    tau[j] = -s->k[j] * q[s->q_index[j]] - s->damping * u[s->u_index[j]];
  const double pos[3] = {q[0], q[1], q[2]};
  if (touching) {
    // One command each: the C API stores a command's second force or torque at the
    // wrong offset (index + i, where the server reads 3 * index + i).
    b3SharedMemoryCommandHandle cmd = b3ApplyExternalForceCommandInit(client);
    b3ApplyExternalForce(cmd, s->body, -1, force, pos, EF_WORLD_FRAME);
    b3SubmitClientCommandAndWaitStatus(client, cmd);
    cmd = b3ApplyExternalForceCommandInit(client);
    b3ApplyExternalTorque(cmd, s->body, -1, torque, EF_WORLD_FRAME);
    b3SubmitClientCommandAndWaitStatus(client, cmd);
  }
  b3SharedMemoryCommandHandle cmd = b3JointControlCommandInit2(client, s->body,
                                                              CONTROL_MODE_TORQUE);
  for (int j = 0; j < s->n_springs; ++j)
    b3JointControlSetDesiredForceTorque(cmd, s->u_index[j], tau[j]);
  b3SubmitClientCommandAndWaitStatus(client, cmd);
}

}  // namespace

extern "C" {

B3_SHARED_API int initPlugin_hopper_step(struct b3PluginContext* context) {
  context->m_userPointer = new (std::nothrow) HopperStep();
  return context->m_userPointer ? SHARED_MEMORY_MAGIC_NUMBER : -1;
}

B3_SHARED_API void exitPlugin_hopper_step(struct b3PluginContext* context) {
  delete static_cast<HopperStep*>(context->m_userPointer);
  context->m_userPointer = nullptr;
}

B3_SHARED_API int executePluginCommand_hopper_step(struct b3PluginContext* context,
                                                   const struct b3PluginArguments* args) {
  HopperStep* s = static_cast<HopperStep*>(context->m_userPointer);
  if (!s || args->m_numInts < 1) return -1;
  switch (args->m_ints[0]) {
    case kConfigure:
      return configure(s, args);
    case kEnable:
      if (args->m_numInts != 2 || !s->configured) return -5;
      s->enabled = args->m_ints[1] != 0;
      return 0;
    case kTicks:
      return static_cast<int>(s->ticks & 0x7fffffff);
    default:
      return -1;
  }
}

B3_SHARED_API int preTickPluginCallback_hopper_step(struct b3PluginContext* context) {
  HopperStep* s = static_cast<HopperStep*>(context->m_userPointer);
  if (!s || !s->enabled) return 0;
  apply_forces(s, context->m_physClient);
  ++s->ticks;
  return 0;
}

}  // extern "C"
