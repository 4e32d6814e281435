// The feet as every walking component numbers them, and their contact modes: one definition
// for the stack, the recorder and the messages (idl/walking.idl's Foot and FootMode follow it).
#pragma once

#include <cstdint>

namespace foothold {

/// Foot indices: 0 the right foot, 1 the left (the order of a robot description's <feet>).
inline constexpr int kRightFoot = 0;
inline constexpr int kLeftFoot = 1;

/// A foot's contact mode in the walking stack (docs/walking.md).
enum class FootMode : std::uint8_t {
  support,   ///< its contact points are in the solver
  swing,     ///< lifted: the swing task of eq. (24) drives it
  landing    ///< touching at one or two points (or a patch off the centre): rotated down (IV-D)
};

inline const char* to_string(FootMode mode) {
  switch (mode) {
    case FootMode::support: return "support";
    case FootMode::swing: return "swing";
    case FootMode::landing: return "landing";
  }
  return "?";
}

}  // namespace foothold
