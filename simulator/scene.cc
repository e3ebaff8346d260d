#include "simulator/scene.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "simulator/surface.h"

namespace hullcast::sim {

struct Scene::Params {
  std::string motion;
  double heading = 0;       // rad, direction of the walk / facing
  double offset = 0;        // m, lateral offset of the walk path / stage position
  double speed = 1.0;       // m/s
  double phase = 0;         // rad, gait / dance phase
  double camera_gap = 0;    // rad, enter_exit: angle between two ring cameras
};

namespace {

constexpr double kDeg = M_PI / 180.0;
const Eigen::Vector3d kX(1, 0, 0), kY(0, 1, 0), kZ(0, 0, 1);
const Eigen::Vector3d kGravity(0, 0, -9.81);

Eigen::Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, kX).toRotationMatrix(); }
Eigen::Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, kY).toRotationMatrix(); }
Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, kZ).toRotationMatrix(); }
double Smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
Eigen::Vector3d Rotate(const Eigen::Vector3d& d, const Eigen::Vector3d& toward, double angle) {
  const Eigen::Vector3d n = d.cross(toward).normalized();
  return std::cos(angle) * d + std::sin(angle) * n.cross(d);
}

Outfit OutfitFor(int actor, uint64_t seed) {
  static const Rgb8 kShirtA[] = {{200, 40, 45}, {40, 70, 190}, {230, 190, 30}, {150, 40, 160}, {230, 110, 20}};
  static const Rgb8 kShirtB[] = {{235, 230, 215}, {250, 240, 120}, {30, 30, 35}, {240, 240, 240}, {60, 60, 160}};
  static const Rgb8 kTrousers[] = {{45, 60, 140}, {70, 70, 75}, {120, 85, 50}, {30, 30, 40}, {150, 140, 120}};
  static const Rgb8 kSkin[] = {{222, 170, 135}, {180, 125, 90}, {240, 200, 170}, {130, 90, 65}};
  std::mt19937_64 rng(seed * 7919 + static_cast<uint64_t>(actor) * 104729 + 17);
  Outfit o;
  o.shirt_a = kShirtA[(rng() + actor) % 5];
  o.shirt_b = kShirtB[(rng() + 2 * actor) % 5];
  o.trousers = kTrousers[(rng() + actor) % 5];
  o.skin = kSkin[rng() % 4];
  return o;
}

// Position of a bone's joint in the model frame under a pose (forward kinematics).
Eigen::Vector3d JointInModel(const Skeleton& s, const ActorPose& pose, int bone) {
  const int parent = BoneParent(bone);
  if (parent < 0) return s.joint[bone];
  return JointInModel(s, pose, parent) + pose.rotation[parent] * (s.joint[bone] - s.joint[parent]);
}

// Limb aiming in the model frame. Rest bend planes: elbows and wrists bend
// forward (+x), knees backward (−x).
void AimLimb(const Skeleton& s, ActorPose* pose, int upper, int lower, const Eigen::Vector3d& d_upper,
             const Eigen::Vector3d& d_lower, const Eigen::Vector3d& bend_toward) {
  const Eigen::Vector3d rest_toward = upper >= kLThigh ? -kX : kX;
  const Eigen::Vector3d n_rest = s.Direction(upper).cross(rest_toward).normalized();
  Eigen::Vector3d n = d_upper.cross(bend_toward);
  if (n.norm() < 1e-6) n = d_upper.unitOrthogonal();
  n.normalize();
  pose->rotation[upper] = AimRotation(s.Direction(upper), n_rest, d_upper, n);
  pose->rotation[lower] = AimRotation(s.Direction(lower), n_rest, d_lower, n);
}

// Arm from angles: abduction from vertical (0 = hanging, 90° = horizontal),
// forward flexion, elbow flexion. side 0 = left, 1 = right.
void ArmAngles(const Skeleton& s, ActorPose* pose, int side, double abduct, double flex, double elbow) {
  const double sign = side == 0 ? 1 : -1;
  const Eigen::Vector3d d = Rz(0) * (Ry(-flex) * (Rx(sign * abduct) * -kZ));
  const Eigen::Vector3d toward = (kX + 0.3 * kZ).normalized();
  const Eigen::Vector3d dl = Rotate(d, toward, elbow);
  const int ua = side == 0 ? kLUpperArm : kRUpperArm;
  AimLimb(s, pose, ua, ua + 1, d, dl, toward);
  pose->rotation[ua + 2] = pose->rotation[ua + 1];
}

// Two-bone inverse kinematics: wrist to `target` (model frame); the forearm bends
// toward `toward` (the elbow points away from it). Out-of-reach targets are
// approached along the same line.
void ArmIK(const Skeleton& s, ActorPose* pose, int side, const Eigen::Vector3d& target,
           const Eigen::Vector3d& toward) {
  const int ua = side == 0 ? kLUpperArm : kRUpperArm;
  const Eigen::Vector3d shoulder = JointInModel(s, *pose, ua);
  const double l1 = s.Length(ua), l2 = s.Length(ua + 1);
  Eigen::Vector3d u = target - shoulder;
  const double dist = std::clamp(u.norm(), std::abs(l1 - l2) + 1e-3, l1 + l2 - 1e-3);
  u.normalize();
  Eigen::Vector3d f = toward - toward.dot(u) * u;
  if (f.norm() < 1e-6) f = u.unitOrthogonal();
  f.normalize();
  const double cos_b = std::clamp((l1 * l1 + dist * dist - l2 * l2) / (2 * l1 * dist), -1.0, 1.0);
  const double sin_b = std::sqrt(1 - cos_b * cos_b);
  const Eigen::Vector3d d_upper = cos_b * u - sin_b * f;
  const Eigen::Vector3d elbow = shoulder + l1 * d_upper;
  const Eigen::Vector3d d_lower = (shoulder + dist * u - elbow).normalized();
  AimLimb(s, pose, ua, ua + 1, d_upper, d_lower, f);
  pose->rotation[ua + 2] = pose->rotation[ua + 1];
}

void LegAngles(const Skeleton& s, ActorPose* pose, int side, double abduct, double flex, double knee,
               double foot_pitch = 0) {
  const double sign = side == 0 ? 1 : -1;
  const Eigen::Vector3d d = Ry(-flex) * (Rx(sign * abduct) * -kZ);
  const Eigen::Vector3d toward = -kX;
  const Eigen::Vector3d dl = Rotate(d, toward, knee);
  const int th = side == 0 ? kLThigh : kRThigh;
  AimLimb(s, pose, th, th + 1, d, dl, toward);
  pose->rotation[th + 2] = Ry(foot_pitch);
}

void Torso(ActorPose* pose, double yaw, double bend, double twist) {
  pose->rotation[kPelvis] = Rz(yaw);
  pose->rotation[kSpine] = Rz(yaw + 0.5 * twist) * Ry(0.5 * bend);
  pose->rotation[kChest] = Rz(yaw + twist) * Ry(bend);
  pose->rotation[kNeck] = pose->rotation[kChest];
  pose->rotation[kHead] = Rz(yaw + 0.5 * twist) * Ry(0.5 * bend);
}

// Gait (a simple sinusoidal walk cycle): amplitude a in [0, 1] fades it out at turns.
void Gait(const Skeleton& s, ActorPose* pose, double phase, double a) {
  const double c = std::sin(phase);
  for (int side = 0; side < 2; ++side) {
    const double sgn = side == 0 ? 1 : -1;
    const double ph = phase + (side == 0 ? 0 : M_PI);
    LegAngles(s, pose, side, 5 * kDeg, a * 25 * kDeg * std::sin(ph), 4 * kDeg + a * 45 * kDeg * std::max(0.0, std::cos(ph)),
              a * 10 * kDeg * std::sin(ph));
    ArmAngles(s, pose, side, 14 * kDeg, -a * 22 * kDeg * std::sin(ph), 15 * kDeg + a * 15 * kDeg * std::max(0.0, -std::sin(ph)));
    (void)sgn;
  }
  (void)c;
}

// Ping-pong path from a to b and back with turns on the spot: position, facing
// yaw and gait amplitude at time t; the gait phase advances with distance walked.
struct PathState {
  Eigen::Vector2d position;
  double yaw;
  double amplitude;
  double distance;
};
PathState PingPong(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double speed, double t) {
  const double len = (b - a).norm();
  const double walk = len / speed, turn = 1.2, period = 2 * (walk + turn);
  const double yaw_ab = std::atan2((b - a).y(), (b - a).x());
  double tau = std::fmod(t, period);
  const double laps = std::floor(t / period);
  PathState st;
  st.distance = laps * 2 * len;
  auto fade = [&](double x) { return Smooth(std::min(x, walk - x) / 0.4); };
  if (tau < walk) {
    st.position = a + (b - a) * (tau / walk);
    st.yaw = yaw_ab;
    st.amplitude = fade(tau);
    st.distance += tau * speed;
  } else if (tau < walk + turn) {
    st.position = b;
    st.yaw = yaw_ab + M_PI * Smooth((tau - walk) / turn);
    st.amplitude = 0;
    st.distance += len;
  } else if (tau < 2 * walk + turn) {
    const double x = tau - walk - turn;
    st.position = b + (a - b) * (x / walk);
    st.yaw = yaw_ab + M_PI;
    st.amplitude = fade(x);
    st.distance += len + x * speed;
  } else {
    st.position = a;
    st.yaw = yaw_ab + M_PI + M_PI * Smooth((tau - 2 * walk - turn) / turn);
    st.amplitude = 0;
    st.distance += 2 * len;
  }
  return st;
}

Eigen::Quaterniond Quat(const Eigen::Matrix3d& r) { return Eigen::Quaterniond(r).normalized(); }

// Juggling schedule (period 2 s): the club goes right → left high (0.25–0.95 s)
// and back left → right (1.25–1.95 s) with one turn each; the ball passes low
// under it, left → right (0.55–0.85 s) and right → left (1.55–1.85 s). Each hand
// holds at most one prop at a time.
struct Segment {
  double t0, t1;
  int from_hand, to_hand;  // bone ids; equal when held
};
constexpr double kJugglePeriod = 2.0;
const std::vector<Segment>& JuggleSchedule(int prop) {
  static const std::vector<Segment> club = {{0.0, 0.25, kRHand, kRHand},   {0.25, 0.95, kRHand, kLHand},
                                            {0.95, 1.25, kLHand, kLHand},  {1.25, 1.95, kLHand, kRHand},
                                            {1.95, 2.0, kRHand, kRHand}};
  static const std::vector<Segment> ball = {{0.0, 0.55, kLHand, kLHand},   {0.55, 0.85, kLHand, kRHand},
                                            {0.85, 1.55, kRHand, kRHand},  {1.55, 1.85, kRHand, kLHand},
                                            {1.85, 2.0, kLHand, kLHand}};
  return prop == 0 ? club : ball;
}

}  // namespace

Result<std::unique_ptr<Scene>> Scene::Create(const SimOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<Scene> scene(new Scene());
  scene->options_ = options;
  auto params = std::make_shared<Params>();
  params->motion = options.motion;
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ull + 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  params->heading = 2 * M_PI * unit(rng);
  params->offset = -0.2 + 0.4 * unit(rng);
  params->speed = 0.8 + 0.3 * unit(rng);
  params->phase = 2 * M_PI * unit(rng);
  params->camera_gap = 2 * M_PI / std::max(1, options.num_cameras);
  scene->params_ = params;

  const int actors = options.motion == "handshake" ? 2 : 1;
  for (int a = 0; a < actors; ++a) {
    const double height = options.actor_height * (a == 0 ? 1.0 : 0.93);
    scene->actors_.push_back(BuildBody(height, options.mesh_step, OutfitFor(a, options.seed)));
    std::vector<uint32_t> feet;
    const auto& part = scene->actors_.back().rest.int_attributes.at("part");
    for (uint32_t v = 0; v < part.size(); ++v)
      if (part[v] == kLFoot || part[v] == kRFoot) feet.push_back(v);
    scene->foot_vertices_.push_back(std::move(feet));
  }
  if (options.motion == "juggle") {
    const double s = options.actor_height / 1.75;
    PropModel club{"club", {}};
    std::vector<std::pair<double, double>> profile = {{-0.25, 0}};
    const double knob = 0.022 * s;
    profile.push_back({-0.25 * s + 0.004, knob * 0.7});
    profile.push_back({-0.245 * s, knob});
    profile.push_back({-0.235 * s, knob});
    for (int i = 0; i <= 16; ++i) {  // handle 1.6 cm thick, swelling to a 4.5 cm body, tapering to the end
      const double z = -0.225 * s + i * (0.465 * s / 16);
      const double u = (z / s + 0.225) / 0.465;
      double r = 0.016 + 0.029 * Smooth((u - 0.3) / 0.4);
      if (u > 0.85) r -= 0.02 * Smooth((u - 0.85) / 0.15);
      profile.push_back({z, r * s});
    }
    profile.push_back({0.25 * s, 0});
    profile.front().first = -0.25 * s;
    club.rest = LatheMesh(profile, 18);
    club.rest.colors.resize(club.rest.num_vertices());
    for (size_t v = 0; v < club.rest.num_vertices(); ++v) {
      const double z = club.rest.positions[v].z() / s;
      club.rest.colors[v] = z < -0.08 ? Rgb8{240, 240, 240} : (z > 0.05 && z < 0.09 ? Rgb8{30, 40, 160} : Rgb8{220, 30, 30});
    }
    scene->props_.push_back(std::move(club));
    PropModel ball{"ball", {}};
    std::vector<std::pair<double, double>> sphere;
    const double r = 0.065 * s;
    for (int i = 0; i <= 12; ++i) {
      const double a = M_PI * (1.0 - i / 12.0);
      sphere.push_back({r * std::cos(a), r * std::sin(a)});
    }
    ball.rest = LatheMesh(sphere, 20);
    ball.rest.colors.resize(ball.rest.num_vertices());
    for (size_t v = 0; v < ball.rest.num_vertices(); ++v)
      ball.rest.colors[v] = std::abs(ball.rest.positions[v].z()) < 0.3 * r ? Rgb8{245, 245, 245} : Rgb8{240, 130, 20};
    scene->props_.push_back(std::move(ball));
  }

  // Combined rest mesh: actors, then props.
  TriangleMesh& rest = scene->rest_;
  auto& part = rest.int_attributes["part"];
  auto append = [&](const TriangleMesh& m, const std::vector<int32_t>& labels) {
    const uint32_t base = static_cast<uint32_t>(rest.num_vertices());
    rest.positions.insert(rest.positions.end(), m.positions.begin(), m.positions.end());
    rest.colors.insert(rest.colors.end(), m.colors.begin(), m.colors.end());
    part.insert(part.end(), labels.begin(), labels.end());
    for (const Triangle& f : m.faces)
      rest.AddFace(VertexId(f[0].value + base), VertexId(f[1].value + base), VertexId(f[2].value + base));
    return static_cast<size_t>(base);
  };
  for (int a = 0; a < actors; ++a) {
    std::vector<int32_t> labels = scene->actors_[a].rest.int_attributes.at("part");
    for (auto& l : labels) l += a * kPartsPerActor;
    scene->actor_offset_.push_back(append(scene->actors_[a].rest, labels));
    for (int b = 0; b < kNumBones; ++b)
      scene->part_names_.push_back({"actor" + std::to_string(a) + "/" + BoneName(b), a * kPartsPerActor + b});
  }
  for (size_t p = 0; p < scene->props_.size(); ++p) {
    const int32_t id = kFirstPropPart + static_cast<int32_t>(p);
    scene->prop_offset_.push_back(
        append(scene->props_[p].rest, std::vector<int32_t>(scene->props_[p].rest.num_vertices(), id)));
    scene->part_names_.push_back({"prop" + std::to_string(p) + "/" + scene->props_[p].name, id});
  }

  const double s = options.actor_height / 1.75;
  scene->capture_height_ = 2.0 * std::max(1.0, s);
  if (options.motion == "walk") scene->capture_radius_ = 1.0 + 0.2 + 0.45 * s;
  else if (options.motion == "spin") scene->capture_radius_ = 0.95 * s;
  else if (options.motion == "dance") scene->capture_radius_ = 0.25 + 0.9 * s;
  else if (options.motion == "handshake") scene->capture_radius_ = 0.45 + 0.6 * s;
  else if (options.motion == "juggle") scene->capture_radius_ = 0.9 * s;
  else scene->capture_radius_ = 1.3;  // enter_exit leaves the volume on purpose
  return scene;
}

ActorPose Scene::PoseActor(int actor, double t) const {
  const Params& p = *params_;
  const Skeleton& s = actors_[actor].skeleton;
  const double sc = s.scale;
  ActorPose pose;
  Eigen::Vector2d where(0, 0);
  double yaw = p.heading;
  // Arms are set after the model frame is final (they may aim at world targets).
  std::function<void(ActorPose*)> arms = [](ActorPose*) {};

  if (p.motion == "walk" || p.motion == "enter_exit") {
    Eigen::Vector2d a, b;
    if (p.motion == "walk") {
      const Eigen::Vector2d dir(std::cos(p.heading), std::sin(p.heading)), perp(-dir.y(), dir.x());
      a = -1.0 * dir + p.offset * perp;
      b = 1.0 * dir + p.offset * perp;
    } else {
      // Between two ring cameras, from outside the ring to the far side and back.
      const double ang = std::floor(p.heading / p.camera_gap) * p.camera_gap + 0.5 * p.camera_gap;
      const Eigen::Vector2d dir(std::cos(ang), std::sin(ang));
      a = 4.7 * dir;
      b = -4.7 * dir;
    }
    const PathState st = PingPong(a, b, p.speed, t);
    where = st.position;
    yaw = st.yaw;
    const double stride = 1.3 * sc;
    const double phase = p.phase + 2 * M_PI * st.distance / stride;
    Torso(&pose, 0, 3 * kDeg, st.amplitude * 6 * kDeg * std::sin(phase));
    Gait(s, &pose, phase, st.amplitude);
  } else if (p.motion == "dance") {
    const double b = 2 * M_PI * t / 2.0 + p.phase;
    const double close = Smooth(0.5 - 0.5 * std::cos(b) * 1.3);  // 1 = arms on the torso, feet together
    where = Eigen::Vector2d(0.15 * std::cos(p.heading + 1), 0.15 * std::sin(p.heading + 1));
    yaw = p.heading + 25 * kDeg * std::sin(0.5 * b);
    Torso(&pose, 0, 4 * kDeg * std::sin(b), 12 * kDeg * std::sin(0.5 * b));
    const double knee = 8 * kDeg + 12 * kDeg * (0.5 + 0.5 * std::sin(2 * b));
    for (int side = 0; side < 2; ++side) LegAngles(s, &pose, side, (16 - 21 * close) * kDeg, 4 * kDeg, knee);
    arms = [&s, close, sc](ActorPose* q) {
      for (int side = 0; side < 2; ++side) {
        const double sign = side == 0 ? 1 : -1;
        // Open: arms up and out. Closed: wrists on the belly, upper arms against the sides.
        ArmAngles(s, q, side, 100 * kDeg, 10 * kDeg, 25 * kDeg);
        const int ua = side == 0 ? kLUpperArm : kRUpperArm;
        const Eigen::Vector3d sh = JointInModel(s, *q, ua);
        const Eigen::Vector3d d_up = q->rotation[ua] * s.Direction(ua);
        const Eigen::Vector3d d_lo = q->rotation[ua + 1] * s.Direction(ua + 1);
        const Eigen::Vector3d open = sh + s.Length(ua) * d_up + s.Length(ua + 1) * d_lo;
        // Wrists just inside the belly surface, the left one higher so the hands do not collide.
        const Eigen::Vector3d closed =
            JointInModel(s, *q, kSpine) + q->rotation[kSpine] * (sc * Eigen::Vector3d(0.12, sign * 0.07, side == 0 ? 0.08 : -0.03));
        const Eigen::Vector3d target = (1 - close) * open + close * closed;
        ArmIK(s, q, side, target, (kX + (1 - close) * 0.5 * kZ).normalized());
      }
    };
  } else if (p.motion == "handshake") {
    const Eigen::Vector2d dir(std::cos(p.heading), std::sin(p.heading));
    const double half = 0.37 * std::sqrt(sc);
    where = (actor == 0 ? -half : half) * dir;
    yaw = p.heading + (actor == 0 ? 0 : M_PI);
    Torso(&pose, 0, 4 * kDeg, 0);
    for (int side = 0; side < 2; ++side) LegAngles(s, &pose, side, 6 * kDeg, 0, 5 * kDeg);
    const double cycle = std::fmod(t + 0.0, 4.0);
    const double reach = Smooth(cycle / 0.9) * (1 - Smooth((cycle - 3.1) / 0.9));
    const double shake = 0.05 * sc * std::sin(2 * M_PI * 2.5 * t) * Smooth((cycle - 0.9) / 0.3) *
                         (1 - Smooth((cycle - 2.8) / 0.3));
    const Eigen::Vector3d meet(0, 0, 1.02 * sc + shake);  // world point between the actors (set below)
    const Eigen::Vector2d mid2 = Eigen::Vector2d::Zero();
    arms = [&s, reach, meet, mid2, dir, actor, this](ActorPose* q) {
      ArmAngles(s, q, 0, 12 * kDeg, 0, 12 * kDeg);
      ArmAngles(s, q, 1, 12 * kDeg, 0, 12 * kDeg);
      const int ua = kRUpperArm;
      const Eigen::Vector3d sh = JointInModel(s, *q, ua);
      const Eigen::Vector3d hang = sh + s.Length(ua) * (q->rotation[ua] * s.Direction(ua)) +
                                   s.Length(ua + 1) * (q->rotation[ua + 1] * s.Direction(ua + 1));
      // Palms meet at the midpoint, each wrist 6 cm short of it on its own side.
      const Eigen::Vector3d meet_world(mid2.x(), mid2.y(), meet.z());
      const Eigen::Vector3d e(dir.x(), dir.y(), 0);
      const Eigen::Vector3d wrist_world = meet_world + (actor == 0 ? -1.0 : 1.0) * 0.065 * e;
      const Eigen::Vector3d wrist = q->world_from_model.Inverse() * wrist_world;
      ArmIK(s, q, 1, (1 - reach) * hang + reach * wrist, (kX - 0.2 * kY + 0.4 * kZ).normalized());
      (void)this;
    };
  } else if (p.motion == "juggle") {
    where = Eigen::Vector2d::Zero();
    yaw = p.heading;
    Torso(&pose, 0, 5 * kDeg, 0);
    for (int side = 0; side < 2; ++side) LegAngles(s, &pose, side, 8 * kDeg, 0, 8 * kDeg);
    arms = [&s, t, sc](ActorPose* q) {
      for (int side = 0; side < 2; ++side) {
        const double sign = side == 0 ? 1 : -1;
        // Hands scoop in small circles, the right half a beat ahead of the left.
        const double ph = 2 * M_PI * t / 1.0 + (side == 0 ? M_PI : 0);
        const Eigen::Vector3d target =
            sc * Eigen::Vector3d(0.30 + 0.03 * std::cos(ph), sign * (0.21 - 0.03 * std::sin(ph)), 0.98 + 0.04 * std::sin(ph));
        ArmIK(s, q, side, target, (kX + 0.6 * kZ - sign * 0.2 * kY).normalized());
      }
    };
  } else {  // spin
    where = Eigen::Vector2d(0.1 * std::cos(p.heading), 0.1 * std::sin(p.heading));
    yaw = p.heading + 2 * M_PI * 1.5 * t;
    Torso(&pose, 0, 0, 0);
    for (int side = 0; side < 2; ++side) LegAngles(s, &pose, side, 9 * kDeg, 0, 6 * kDeg);
    arms = [&s, t](ActorPose* q) {
      for (int side = 0; side < 2; ++side)
        ArmAngles(s, q, side, (80 + 8 * std::sin(2 * M_PI * 0.7 * t + side)) * kDeg, 0, 12 * kDeg);
    };
  }

  // Stand on the floor: the lowest foot vertex touches z = 0.
  pose.world_from_model.rotation = Rz(yaw);
  pose.world_from_model.translation = Eigen::Vector3d(where.x(), where.y(), 0);
  {
    const auto xf = SkinningTransforms(s, pose);
    double min_z = 1e9;
    const BodyModel& body = actors_[actor];
    for (uint32_t v : foot_vertices_[actor]) {
      const SkinWeights& w = body.weights[v];
      double z = 0;
      for (int i = 0; i < 4; ++i) z += w.weight[i] * (xf[w.bone[i]] * body.rest.positions[v]).z();
      min_z = std::min(min_z, z);
    }
    pose.world_from_model.translation.z() = -min_z;
  }
  arms(&pose);
  return pose;
}

Rigid3d Scene::HandGrip(int actor, int hand, double t, const PropModel& prop) const {
  const Skeleton& s = actors_[actor].skeleton;
  const auto xf = SkinningTransforms(s, PoseActor(actor, t));
  const Rigid3d& h = xf[hand];
  const Eigen::Vector3d palm = h * (s.joint[hand] + 0.075 * s.Length(hand) / 0.17 * s.Direction(hand));
  const Eigen::Vector3d fwd = h.rotation * s.Direction(hand);
  const double sign = hand == kLHand ? 1 : -1;
  Rigid3d grip;
  if (prop.name == "club") {
    // Handle through the palm, the club pointing forward and up.
    const Eigen::Vector3d axis = (fwd + Eigen::Vector3d(0, 0, 1.2)).normalized();
    grip.rotation = AimRotation(kZ, kX, axis, h.rotation * (sign * kY));
    grip.translation = palm + grip.rotation * Eigen::Vector3d(0, 0, 0.17 * s.scale);
  } else {
    // Resting on top of the hand.
    const double r = prop.rest.positions.back().z();
    grip.rotation = h.rotation;
    grip.translation = palm + Eigen::Vector3d(0, 0, r + 0.02 * s.scale);
  }
  return grip;
}

Rigid3d Scene::PropAt(int prop, double t) const {
  const double period = kJugglePeriod;
  const double base = std::floor(t / period) * period;
  const double tau = t - base;
  for (const Segment& seg : JuggleSchedule(prop)) {
    if (tau < seg.t0 || tau >= seg.t1) continue;
    if (seg.from_hand == seg.to_hand) return HandGrip(0, seg.from_hand, t, props_[prop]);
    // Ballistic flight between the grip at release and the grip at the catch.
    const Rigid3d g0 = HandGrip(0, seg.from_hand, base + seg.t0, props_[prop]);
    const Rigid3d g1 = HandGrip(0, seg.to_hand, base + seg.t1, props_[prop]);
    const double T = seg.t1 - seg.t0, x = tau - seg.t0, u = x / T;
    const Eigen::Vector3d v0 = (g1.translation - g0.translation) / T - 0.5 * kGravity * T;
    Rigid3d out;
    out.translation = g0.translation + v0 * x + 0.5 * kGravity * x * x;
    const Eigen::Matrix3d r = Quat(g0.rotation).slerp(u, Quat(g1.rotation)).toRotationMatrix();
    out.rotation = r * Rx(2 * M_PI * u);  // one full turn about the prop's x axis per throw
    return out;
  }
  return HandGrip(0, kRHand, t, props_[prop]);
}

PosedScene Scene::Pose(double t) const {
  PosedScene out;
  out.time_s = t;
  out.positions.resize(rest_.num_vertices());
  std::vector<Eigen::Vector3d> skinned;
  for (int a = 0; a < num_actors(); ++a) {
    out.bones.push_back(SkinningTransforms(actors_[a].skeleton, PoseActor(a, t)));
    SkinVertices(actors_[a], out.bones.back(), &skinned);
    std::copy(skinned.begin(), skinned.end(), out.positions.begin() + static_cast<long>(actor_offset_[a]));
  }
  for (int p = 0; p < static_cast<int>(props_.size()); ++p) {
    out.props.push_back(PropAt(p, t));
    const TriangleMesh& m = props_[p].rest;
    for (size_t v = 0; v < m.num_vertices(); ++v) out.positions[prop_offset_[p] + v] = out.props.back() * m.positions[v];
  }
  return out;
}

}  // namespace hullcast::sim
