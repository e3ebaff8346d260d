#include "simulator/body.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "simulator/surface.h"

namespace hullcast::sim {
namespace {

constexpr double kTemplateHeight = 1.785;  // top of the head of the template below

struct Capsule {
  int bone;
  Eigen::Vector3d a, b;
  double ra, rb;
};

// Distance-like field of a tapered capsule: distance to the axis segment minus
// the radius interpolated along it. Not an exact SDF for strong tapers, but its
// zero set is the intended shape and it is smooth enough for the blend below.
double CapsuleField(const Capsule& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = c.b - c.a;
  const double t = std::clamp((p - c.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (c.a + t * ab)).norm() - (c.ra + t * (c.rb - c.ra));
}

// Polynomial smooth minimum (Quilez): blends shapes closer than k into one
// surface, so joints (shoulders, hips, neck) have no creases.
double SmoothMin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

Eigen::Vector3d Mirror(const Eigen::Vector3d& v) { return {v.x(), -v.y(), v.z()}; }

Skeleton TemplateSkeleton() {
  Skeleton s;
  const double deg = M_PI / 180.0;
  auto set = [&](int bone, Eigen::Vector3d joint, Eigen::Vector3d tip) {
    s.joint[bone] = joint;
    s.tip[bone] = tip;
  };
  set(kPelvis, {0, 0, 0.95}, {0, 0, 1.05});
  set(kSpine, {0, 0, 1.05}, {0, 0, 1.25});
  set(kChest, {0, 0, 1.25}, {0, 0, 1.46});
  set(kNeck, {0, 0, 1.46}, {0, 0, 1.56});
  set(kHead, {0, 0, 1.56}, {0, 0, 1.785});
  // Arms in an A-pose, 40° from vertical.
  const Eigen::Vector3d arm(0, std::sin(40 * deg), -std::cos(40 * deg));
  const Eigen::Vector3d shoulder(0, 0.19, 1.42);
  const Eigen::Vector3d elbow = shoulder + 0.29 * arm;
  const Eigen::Vector3d wrist = elbow + 0.26 * arm;
  set(kLUpperArm, shoulder, elbow);
  set(kLForearm, elbow, wrist);
  set(kLHand, wrist, wrist + 0.17 * arm);
  // Legs spread 4°.
  const Eigen::Vector3d leg(0, std::sin(4 * deg), -std::cos(4 * deg));
  const Eigen::Vector3d hip(0, 0.09, 0.92);
  const Eigen::Vector3d knee = hip + 0.43 * leg;
  const Eigen::Vector3d ankle = knee + 0.42 * leg;
  set(kLThigh, hip, knee);
  set(kLShin, knee, ankle);
  set(kLFoot, ankle, ankle + Eigen::Vector3d(0.17, 0, -0.03));
  // Right side mirrors the left.
  const std::pair<int, int> mirror[] = {{kLUpperArm, kRUpperArm}, {kLForearm, kRForearm}, {kLHand, kRHand},
                                        {kLThigh, kRThigh},       {kLShin, kRShin},       {kLFoot, kRFoot}};
  for (auto [l, r] : mirror) set(r, Mirror(s.joint[l]), Mirror(s.tip[l]));
  return s;
}

std::vector<Capsule> TemplateCapsules(const Skeleton& s) {
  std::vector<Capsule> c;
  c.push_back({kPelvis, {0, -0.08, 0.93}, {0, 0.08, 0.93}, 0.125, 0.125});
  c.push_back({kSpine, {0, -0.07, 1.12}, {0, 0.07, 1.12}, 0.115, 0.115});
  c.push_back({kChest, {0, -0.10, 1.32}, {0, 0.10, 1.32}, 0.125, 0.125});
  c.push_back({kChest, {0, -0.14, 1.415}, {0, 0.14, 1.415}, 0.075, 0.075});
  c.push_back({kNeck, {0, 0, 1.44}, {0, 0, 1.57}, 0.05, 0.05});
  c.push_back({kHead, {0.01, 0, 1.62}, {0.01, 0, 1.69}, 0.095, 0.095});
  c.push_back({kHead, {0.06, 0, 1.60}, {0.06, 0, 1.62}, 0.04, 0.03});  // nose/jaw bump: a front for the face
  for (int side = 0; side < 2; ++side) {
    const int ua = side ? kRUpperArm : kLUpperArm, fa = side ? kRForearm : kLForearm, ha = side ? kRHand : kLHand;
    const int th = side ? kRThigh : kLThigh, sh = side ? kRShin : kLShin, ft = side ? kRFoot : kLFoot;
    c.push_back({ua, s.joint[ua], s.tip[ua], 0.05, 0.04});
    c.push_back({fa, s.joint[fa], s.tip[fa], 0.04, 0.032});
    const Eigen::Vector3d d = s.Direction(ha);
    c.push_back({ha, s.joint[ha] + 0.02 * d, s.joint[ha] + 0.135 * d, 0.035, 0.03});
    c.push_back({th, s.joint[th], s.tip[th], 0.08, 0.055});
    c.push_back({sh, s.joint[sh], s.tip[sh], 0.055, 0.04});
    c.push_back({ft, s.joint[ft] + Eigen::Vector3d(-0.03, 0, -0.03), s.joint[ft] + Eigen::Vector3d(0.15, 0, -0.035),
                 0.04, 0.035});
  }
  return c;
}

Rgb8 ClothingColour(int bone, const Eigen::Vector3d& p, const Outfit& o) {
  auto checks = [&] {
    const long k = static_cast<long>(std::floor(p.x() / o.check_size) + std::floor(p.y() / o.check_size) +
                                     std::floor(p.z() / o.check_size));
    return (k & 1) ? o.shirt_a : o.shirt_b;
  };
  switch (bone) {
    case kHead:
      if (p.z() > 1.675 || (p.x() < -0.02 && p.z() > 1.58)) return o.hair;
      return o.skin;
    case kNeck:
    case kLForearm:
    case kRForearm:
    case kLHand:
    case kRHand:
      return o.skin;
    case kSpine:
    case kChest:
    case kLUpperArm:
    case kRUpperArm:
      return checks();
    case kPelvis:
      return p.z() > 1.0 ? checks() : o.trousers;
    case kLFoot:
    case kRFoot:
      return o.shoes;
    default:
      return p.z() < 0.11 ? o.shoes : o.trousers;
  }
}

}  // namespace

const char* BoneName(int bone) {
  static const char* kNames[kNumBones] = {"pelvis",     "spine",     "chest",   "neck",    "head",   "l_upper_arm",
                                          "l_forearm",  "l_hand",    "r_upper_arm", "r_forearm", "r_hand",
                                          "l_thigh",    "l_shin",    "l_foot",  "r_thigh", "r_shin", "r_foot"};
  return bone >= 0 && bone < kNumBones ? kNames[bone] : "?";
}

int BoneParent(int bone) {
  static const int kParent[kNumBones] = {-1,         kPelvis,    kSpine,  kChest,  kNeck,   kChest,
                                         kLUpperArm, kLForearm,  kChest,  kRUpperArm, kRForearm,
                                         kPelvis,    kLThigh,    kLShin,  kPelvis, kRThigh, kRShin};
  return kParent[bone];
}

BodyModel BuildBody(double height, double step, const Outfit& outfit) {
  BodyModel body;
  const Skeleton templ = TemplateSkeleton();
  const std::vector<Capsule> capsules = TemplateCapsules(templ);
  const double blend = 0.025;

  // The field in template units; the mesh is scaled to `height` afterwards.
  auto field = [&](const Eigen::Vector3d& p) {
    double f = CapsuleField(capsules[0], p);
    for (size_t i = 1; i < capsules.size(); ++i) f = SmoothMin(f, CapsuleField(capsules[i], p), blend);
    return f;
  };
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const Capsule& c : capsules) {
    const double r = std::max(c.ra, c.rb);
    lo = lo.cwiseMin(c.a.cwiseMin(c.b) - Eigen::Vector3d::Constant(r));
    hi = hi.cwiseMax(c.a.cwiseMax(c.b) + Eigen::Vector3d::Constant(r));
  }
  body.rest = ExtractIsosurface(field, lo, hi, step, /*smoothing_iterations=*/4);

  // Part label = nearest bone; skinning weights blend the nearest bone with its
  // parent and children by how close their shapes are (Gaussian falloff), so
  // joints bend smoothly (linear-blend skinning, Magnenat-Thalmann et al. 1988).
  std::array<double, kNumBones> dist;
  const double sigma = 0.03;
  auto& part = body.rest.int_attributes["part"];
  part.resize(body.rest.num_vertices());
  body.weights.resize(body.rest.num_vertices());
  body.rest.colors.resize(body.rest.num_vertices());
  for (size_t v = 0; v < body.rest.num_vertices(); ++v) {
    const Eigen::Vector3d& p = body.rest.positions[v];
    dist.fill(1e9);
    for (const Capsule& c : capsules) dist[c.bone] = std::min(dist[c.bone], CapsuleField(c, p));
    const int nearest = static_cast<int>(std::min_element(dist.begin(), dist.end()) - dist.begin());
    part[v] = nearest;
    body.rest.colors[v] = ClothingColour(nearest, p, outfit);
    std::vector<std::pair<double, int>> cand;
    for (int b = 0; b < kNumBones; ++b) {
      if (b != nearest && BoneParent(b) != nearest && BoneParent(nearest) != b) continue;
      const double x = (dist[b] - dist[nearest]) / sigma;
      const double w = std::exp(-x * x);
      if (w > 0.01) cand.push_back({w, b});
    }
    std::sort(cand.begin(), cand.end(), [](auto& a, auto& b) { return a.first > b.first; });
    if (cand.size() > 4) cand.resize(4);
    double sum = 0;
    for (auto& c : cand) sum += c.first;
    SkinWeights& sw = body.weights[v];
    sw.weight.fill(0);
    sw.bone.fill(static_cast<int16_t>(nearest));
    for (size_t i = 0; i < cand.size(); ++i) {
      sw.bone[i] = static_cast<int16_t>(cand[i].second);
      sw.weight[i] = static_cast<float>(cand[i].first / sum);
    }
  }

  // Scale to the requested height; feet on the floor.
  const double scale = height / kTemplateHeight;
  for (auto& p : body.rest.positions) p *= scale;
  double min_z = 1e9;
  for (auto& p : body.rest.positions) min_z = std::min(min_z, p.z());
  for (auto& p : body.rest.positions) p.z() -= min_z;
  body.skeleton = templ;
  body.skeleton.scale = scale;
  for (int b = 0; b < kNumBones; ++b) {
    body.skeleton.joint[b] = templ.joint[b] * scale - Eigen::Vector3d(0, 0, min_z);
    body.skeleton.tip[b] = templ.tip[b] * scale - Eigen::Vector3d(0, 0, min_z);
  }
  return body;
}

std::array<Rigid3d, kNumBones> SkinningTransforms(const Skeleton& s, const ActorPose& pose) {
  std::array<Eigen::Vector3d, kNumBones> joint_in_model;
  std::array<Rigid3d, kNumBones> out;
  for (int b = 0; b < kNumBones; ++b) {  // parents come before children in the enum
    const int parent = BoneParent(b);
    joint_in_model[b] = parent < 0 ? s.joint[b]
                                   : joint_in_model[parent] + pose.rotation[parent] * (s.joint[b] - s.joint[parent]);
    Rigid3d model_from_rest;
    model_from_rest.rotation = pose.rotation[b];
    model_from_rest.translation = joint_in_model[b] - pose.rotation[b] * s.joint[b];
    out[b] = pose.world_from_model * model_from_rest;
  }
  return out;
}

void SkinVertices(const BodyModel& body, const std::array<Rigid3d, kNumBones>& world_from_rest,
                  std::vector<Eigen::Vector3d>* out) {
  const size_t n = body.rest.num_vertices();
  out->resize(n);
  for (size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d& x = body.rest.positions[v];
    const SkinWeights& w = body.weights[v];
    Eigen::Vector3d y = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i) {
      if (w.weight[i] == 0) break;
      y += static_cast<double>(w.weight[i]) * (world_from_rest[w.bone[i]] * x);
    }
    (*out)[v] = y;
  }
}

Eigen::Matrix3d AimRotation(const Eigen::Vector3d& d_rest, const Eigen::Vector3d& n_rest, const Eigen::Vector3d& d,
                            const Eigen::Vector3d& n) {
  auto frame = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d e0 = a.normalized();
    Eigen::Vector3d e1 = b - b.dot(e0) * e0;
    if (e1.norm() < 1e-9) e1 = e0.unitOrthogonal();
    e1.normalize();
    Eigen::Matrix3d f;
    f << e0, e1, e0.cross(e1);
    return f;
  };
  return frame(d, n) * frame(d_rest, n_rest).transpose();
}

}  // namespace hullcast::sim
