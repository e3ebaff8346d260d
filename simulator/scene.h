// The scene content and choreography: actors (BodyModel), props (ball, club) and
// the motion named in the options, evaluated at any instant. Pure functions of
// (options, time): deterministic from the seed, no state between frames.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "simulator/body.h"
#include "simulator/studio.h"

namespace hullcast::sim {

struct PropModel {
  std::string name;   // "ball", "club"
  TriangleMesh rest;  // centred at the origin, long axis z, colours
};

// One instant of the scene: per actor its skinned vertices and per-bone
// transforms, per prop its transform. Vertices are in the order of Scene::rest().
struct PosedScene {
  double time_s = 0;
  std::vector<std::array<Rigid3d, kNumBones>> bones;  // per actor: world_from_rest per bone
  std::vector<Rigid3d> props;                         // per prop: world_from_prop
  std::vector<Eigen::Vector3d> positions;             // all vertices (actors, then props)
};

class Scene {
 public:
  static Result<std::unique_ptr<Scene>> Create(const SimOptions& options);

  PosedScene Pose(double time_s) const;
  // Actors then props: faces, colours, "part" attribute, rest positions.
  const TriangleMesh& rest() const { return rest_; }
  // Names and part ids of the transforms in PosedScene order (bones of every actor, then props).
  const std::vector<std::pair<std::string, int32_t>>& part_names() const { return part_names_; }
  int num_actors() const { return static_cast<int>(actors_.size()); }
  // Where the motion keeps the actors (m): the capture volume the cameras must see.
  double capture_radius() const { return capture_radius_; }
  double capture_height() const { return capture_height_; }

  struct Params;  // seeded motion parameters

 private:
  Scene() = default;
  ActorPose PoseActor(int actor, double t) const;
  Rigid3d PropAt(int prop, double t) const;
  Rigid3d HandGrip(int actor, int hand_bone, double t, const PropModel& prop) const;

  SimOptions options_;
  std::vector<BodyModel> actors_;
  std::vector<std::vector<uint32_t>> foot_vertices_;  // per actor: rest vertices of the feet
  std::vector<PropModel> props_;
  TriangleMesh rest_;
  std::vector<size_t> actor_offset_, prop_offset_;
  std::vector<std::pair<std::string, int32_t>> part_names_;
  double capture_radius_ = 1.5, capture_height_ = 2.0;
  std::shared_ptr<const Params> params_;
};

}  // namespace hullcast::sim
