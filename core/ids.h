// Typed ids (DESIGN.md §6): a VertexId cannot be passed where a FaceId is meant.
#pragma once

#include <compare>
#include <cstdint>
#include <functional>
#include <limits>

namespace hullcast {

template <typename Tag, typename Rep = uint32_t>
struct TypedId {
  using value_type = Rep;
  static constexpr Rep kInvalid = std::numeric_limits<Rep>::max();

  constexpr TypedId() = default;
  constexpr explicit TypedId(Rep v) : value(v) {}

  constexpr bool valid() const { return value != kInvalid; }
  constexpr auto operator<=>(const TypedId&) const = default;
  constexpr TypedId& operator++() { ++value; return *this; }

  Rep value = kInvalid;
};

using VertexId = TypedId<struct VertexTag>;
using FaceId = TypedId<struct FaceTag>;
// Index of a camera inside one room's calibration (0..N-1); the human-readable
// name (serial, "cam03") lives in CameraInfo.
using CameraIndex = TypedId<struct CameraTag>;
// One synchronized instant of the room: the trigger count (or shared-clock slot).
using FrameId = TypedId<struct FrameTag, uint64_t>;

}  // namespace hullcast

template <typename Tag, typename Rep>
struct std::hash<hullcast::TypedId<Tag, Rep>> {
  size_t operator()(const hullcast::TypedId<Tag, Rep>& id) const noexcept {
    return std::hash<Rep>()(id.value);
  }
};
