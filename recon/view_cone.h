// One view's viewing cone as the polygons EPVH intersects (recon/epvh.h).
//
// EPVH builds one cone face per ring edge; this file decides which rings a
// view contributes: its silhouette, undistorted, with what the image border
// means applied (the border is not an outline, METHODS.md "objects cut by an
// image border must not create hull faces on the border").
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/polygon.h"
#include "recon/epvh.h"

namespace hullcast::recon {

struct ViewCone {
  // Rings in undistorted pixel coordinates: outer rings positive area, holes
  // negative (core/polygon.h); each ring edge becomes one cone face.
  std::vector<Ring> rings;
  // False: the view constrains nothing and is left out of the intersection.
  // True with no rings: the cone is empty (so is the hull).
  bool constrains = true;
  // The cone is the complement of the bounded cone over the region the rings
  // enclose (the in-image background B): a camera that constrains only what
  // it sees. Points behind the camera or projecting outside the rings are
  // inside. False: the plain cone over the rings, in front of the camera.
  bool complement = false;
  size_t border_edges = 0;   // silhouette edges on the image border
  size_t invalid_holes = 0;  // holes outside their outer ring: ignored
};

// `camera_index` and `first_face` seed the deterministic jitter
// (EpvhOptions::jitter_px) so that every face of the rig gets its own offset.
ViewCone BuildViewCone(const Camera& camera, const Silhouette& silhouette, uint32_t camera_index,
                       uint32_t first_face, const EpvhOptions& options);

// Removes the mesh's connected components that no camera sees: none of their
// vertices or triangle centroids lies in front of a camera and more than
// `inset_px` inside its image. With cones that leave what a camera does not see
// unconstrained, such components are unobserved space (above every camera's
// field of view, say), not objects: every camera that sees a part of a
// component sees it inside a silhouette (else it would have carved it), so a
// component that holds evidence of an object is seen by at least one camera.
// Returns the number of components removed.
size_t DropUnseenComponents(const std::vector<Camera>& cameras, TriangleMesh& mesh, double inset_px = 0.5);

}  // namespace hullcast::recon
