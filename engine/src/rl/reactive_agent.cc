#include "engine/rl/reactive_agent.h"

#include <cmath>

#include "engine/env/actions.h"

namespace engine {
namespace {

constexpr int kPlusX = 0, kPlusY = 1, kMinusX = 2, kMinusY = 3;  // the action table's directions
constexpr float kOpenExtra_m = 0.3f;  // a blocked way counts as open again past this much more
constexpr float kMinOffset_m = 0.1f;  // a goal offset smaller than this is not worth a detour
constexpr int kStuckSteps = 60;       // no new best d_g for this long: try the other side
constexpr float kProgress_m = 0.05f;

int Opposite(int dir) { return (dir + 2) % 4; }
float Laser(const Observation& obs, int dir) { return obs[3 + dir]; }

}  // namespace

ReactiveAgent::ReactiveAgent(const EnvConfig& config) : config_(config) { Reset(); }

void ReactiveAgent::Reset() {
  have_first_ = false;
  ata_[0] = ata_[1] = ata_[2] = 0.0;
  atb_[0] = atb_[1] = 0.0;
  blocked_dir_ = -1;
  slide_dir_ = -1;
  cleared_m_ = 0.0f;
  stuck_steps_ = 0;
  best_d_g_ = 0.0f;
}

void ReactiveAgent::UpdateGoalEstimate(Vec2 p, float d_g) {
  if (!have_first_) {
    have_first_ = true;
    p0_ = p;
    d0_ = d_g;
    goal_ = {p.x, p.y + d_g};  // the task's layout: the goal lies ahead in +y
    return;
  }
  // |g - p|^2 = d^2 minus the same at p0 is linear in g: 2 (p - p0) . g = b.
  const auto wide = [](float v) { return static_cast<double>(v); };
  const double px = wide(p.x), py = wide(p.y), qx = wide(p0_.x), qy = wide(p0_.y);
  const double d = wide(d_g), d0 = wide(d0_);
  const double ax = 2.0 * (px - qx), ay = 2.0 * (py - qy);
  const double b = (px * px + py * py - d * d) - (qx * qx + qy * qy - d0 * d0);
  ata_[0] += ax * ax;
  ata_[1] += ax * ay;
  ata_[2] += ay * ay;
  atb_[0] += ax * b;
  atb_[1] += ay * b;
  const double det = ata_[0] * ata_[2] - ata_[1] * ata_[1];
  const double trace = ata_[0] + ata_[2];
  if (det > 1e-3 * trace) {  // both axes explored: the goal is determined
    goal_ = {static_cast<float>((ata_[2] * atb_[0] - ata_[1] * atb_[1]) / det),
             static_cast<float>((ata_[0] * atb_[1] - ata_[1] * atb_[0]) / det)};
    return;
  }
  // Moved along one line only: the offset along it is known, the side across it is not.
  const float s = std::hypot(p.x - p0_.x, p.y - p0_.y);
  if (s < 0.05f) return;
  const Vec2 u{(p.x - p0_.x) / s, (p.y - p0_.y) / s};
  const float along = (d0_ * d0_ - d_g * d_g + s * s) / (2.0f * s);
  const float across = std::sqrt(std::fmax(0.0f, d0_ * d0_ - along * along));
  const Vec2 n{-u.y, u.x};
  const Vec2 g1{p0_.x + along * u.x + across * n.x, p0_.y + along * u.y + across * n.y};
  const Vec2 g2{p0_.x + along * u.x - across * n.x, p0_.y + along * u.y - across * n.y};
  // The side nearer the arena's centre line (the goal box spans x in [-0.5, 0.5]) or higher up.
  const bool vertical = std::fabs(u.y) >= std::fabs(u.x);
  goal_ = vertical ? (std::fabs(g1.x) <= std::fabs(g2.x) ? g1 : g2) : (g1.y >= g2.y ? g1 : g2);
}

int ReactiveAgent::FastestSafe(int dir, const Observation& obs) const {
  const float keep_m = config_.drone_radius_m + 0.1f;
  for (int speed = kNumSpeeds - 1; speed >= 0; --speed) {
    const float move_m = ActionSpeed(speed, config_.v_max_mps) * config_.dt_s;
    if (Laser(obs, dir) - move_m > keep_m) return dir * kNumSpeeds + speed;
  }
  return -1;
}

int ReactiveAgent::Decide(const Observation& obs) {
  const Vec2 p{obs[0], obs[1]};
  const float d_g = obs[2];
  const bool first = !have_first_;
  UpdateGoalEstimate(p, d_g);
  if (first) {
    last_p_ = p;
    best_d_g_ = d_g;
  }
  const float moved_m = std::hypot(p.x - last_p_.x, p.y - last_p_.y);
  last_p_ = p;
  if (d_g < best_d_g_ - kProgress_m) {
    best_d_g_ = d_g;
    stuck_steps_ = 0;
  } else if (++stuck_steps_ > kStuckSteps && slide_dir_ >= 0) {
    slide_dir_ = Opposite(slide_dir_);  // the chosen side leads nowhere: try the other
    stuck_steps_ = 0;
  }

  const Vec2 off{goal_.x - p.x, goal_.y - p.y};
  const bool y_first = std::fabs(off.y) >= std::fabs(off.x);
  const int primary = y_first ? (off.y > 0 ? kPlusY : kMinusY) : (off.x > 0 ? kPlusX : kMinusX);
  const int secondary = y_first ? (off.x > 0 ? kPlusX : kMinusX) : (off.y > 0 ? kPlusY : kMinusY);
  const float secondary_off = y_first ? std::fabs(off.x) : std::fabs(off.y);

  if (blocked_dir_ >= 0) {
    // Following a wall: done once the blocked way has been open for kCornerClear_m of sliding,
    // or when the goal no longer lies that way.
    if (Laser(obs, blocked_dir_) > kBlocked_m + kOpenExtra_m) {
      cleared_m_ += moved_m;
    } else {
      cleared_m_ = 0.0f;
    }
    if (cleared_m_ >= kCornerClear_m || (primary != blocked_dir_ && secondary != blocked_dir_))
      blocked_dir_ = -1;
  }
  if (blocked_dir_ < 0) {
    if (Laser(obs, primary) > kBlocked_m) {
      const int a = FastestSafe(primary, obs);
      if (a >= 0) return a;
    }
    if (secondary_off > kMinOffset_m && Laser(obs, secondary) > kBlocked_m) {
      const int a = FastestSafe(secondary, obs);
      if (a >= 0) return a;
    }
    // Blocked: follow the obstacle, towards the goal's side if that way is open.
    blocked_dir_ = primary;
    cleared_m_ = 0.0f;
    const int towards = secondary;
    slide_dir_ = Laser(obs, towards) > kBlocked_m ? towards : Opposite(towards);
  }
  if (Laser(obs, slide_dir_) <= kBlocked_m) slide_dir_ = Opposite(slide_dir_);
  int a = FastestSafe(slide_dir_, obs);
  if (a < 0) a = FastestSafe(Opposite(blocked_dir_), obs);  // boxed in: back off
  if (a >= 0) return a;
  // Nothing is safe: the slowest move along the longest laser.
  int widest = 0;
  for (int dir = 1; dir < 4; ++dir)
    if (Laser(obs, dir) > Laser(obs, widest)) widest = dir;
  return widest * kNumSpeeds;
}

}  // namespace engine
