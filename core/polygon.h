// Polygons with holes in image coordinates (x right, y down). Orientation is the
// sign of the shoelace area computed on (x, y) as stored: outer rings have
// positive area ("counter-clockwise" in the maths convention of METHODS.md;
// it appears clockwise on a y-down screen), holes negative.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace hullcast {

using Ring = std::vector<Eigen::Vector2d>;  // closed implicitly: last → first

double SignedArea(const Ring& ring);
bool IsPositivelyOriented(const Ring& ring);
void Reverse(Ring& ring);

struct PolygonWithHoles {
  Ring outer;               // positive area
  std::vector<Ring> holes;  // negative area each

  // Fixes the orientation of outer and holes in place.
  void Orient();
  double Area() const;  // outer minus holes
  size_t VertexCount() const;
};

// All objects one camera sees in one frame.
using Silhouette = std::vector<PolygonWithHoles>;
size_t VertexCount(const Silhouette& silhouette);

// Even–odd point-in-polygon test over outer and holes.
bool Contains(const PolygonWithHoles& polygon, const Eigen::Vector2d& p);
bool Contains(const Silhouette& silhouette, const Eigen::Vector2d& p);

}  // namespace hullcast
