// Articulated humanoid: a 17-bone skeleton, one closed surface mesh extracted
// once in the rest pose from a smooth union of tapered capsules (marching
// tetrahedra, so the result is a closed 2-manifold by construction), linear-blend
// skinning weights and per-vertex clothing colours. Connectivity never changes,
// so vertex ids are trajectories over frames.
//
// Model frame (rest pose): metres, x forward, y left, z up, feet on z = 0, arms in
// an A-pose (40° from vertical) and legs spread 4° so no limb touches another at rest.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"
#include "core/rigid3.h"

namespace hullcast::sim {

enum Bone : int {
  kPelvis = 0, kSpine, kChest, kNeck, kHead,
  kLUpperArm, kLForearm, kLHand,
  kRUpperArm, kRForearm, kRHand,
  kLThigh, kLShin, kLFoot,
  kRThigh, kRShin, kRFoot,
  kNumBones
};

const char* BoneName(int bone);
int BoneParent(int bone);  // -1 for the pelvis (root)

// Clothing colours of one actor (RGB 0..255). No green: the stage is chroma green.
struct Outfit {
  Rgb8 skin{222, 170, 135};
  Rgb8 hair{60, 38, 25};
  Rgb8 shirt_a{200, 40, 45};   // checked shirt: two colours
  Rgb8 shirt_b{235, 230, 215};
  Rgb8 trousers{45, 60, 140};
  Rgb8 shoes{70, 42, 28};
  double check_size = 0.08;    // m, side of one shirt check (photometric texture)
};

// Rest geometry of the skeleton: joint (proximal end) and tip (distal end) of each bone.
struct Skeleton {
  std::array<Eigen::Vector3d, kNumBones> joint;
  std::array<Eigen::Vector3d, kNumBones> tip;
  double scale = 1.0;  // height / template height
  Eigen::Vector3d Direction(int bone) const { return (tip[bone] - joint[bone]).normalized(); }
  double Length(int bone) const { return (tip[bone] - joint[bone]).norm(); }
};

struct SkinWeights {
  std::array<int16_t, 4> bone{0, 0, 0, 0};
  std::array<float, 4> weight{1, 0, 0, 0};  // sums to 1
};

struct BodyModel {
  Skeleton skeleton;
  TriangleMesh rest;                 // positions, faces, colours, int attribute "part" = bone
  std::vector<SkinWeights> weights;  // one per vertex
};

// Builds an actor of the given height (m) with mesh grid step `step` (m, at the
// 1.75 m template; scales with the height). Deterministic.
BodyModel BuildBody(double height, double step, const Outfit& outfit);

// A pose: each bone's rotation in the actor's model frame (rest = identity) and
// where the model frame is in the world. Joint positions follow by forward
// kinematics from the rest offsets, so bones stay connected.
struct ActorPose {
  Rigid3d world_from_model;
  std::array<Eigen::Matrix3d, kNumBones> rotation;
  ActorPose() { rotation.fill(Eigen::Matrix3d::Identity()); }
};

// Per-bone skinning transforms: world_from_rest[b] maps rest-pose model points
// rigidly attached to bone b to the world.
std::array<Rigid3d, kNumBones> SkinningTransforms(const Skeleton& skeleton, const ActorPose& pose);

// Linear-blend skinning of the rest mesh's vertices into `out` (resized).
void SkinVertices(const BodyModel& body, const std::array<Rigid3d, kNumBones>& world_from_rest,
                  std::vector<Eigen::Vector3d>* out);

// Rotation taking the rest frame (d_rest, n_rest) to (d, n): d is the bone's new
// direction, n the normal of its bending plane (both unit, n ⟂ d after
// orthogonalisation). Used to aim limbs by direction instead of Euler angles.
Eigen::Matrix3d AimRotation(const Eigen::Vector3d& d_rest, const Eigen::Vector3d& n_rest,
                            const Eigen::Vector3d& d, const Eigen::Vector3d& n);

}  // namespace hullcast::sim
