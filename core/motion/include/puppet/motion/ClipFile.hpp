#pragma once

// The runtime clip file (.clip): a puppet::bin container (magic "PUPCLIP", versioned, CRC-32
// checked). Version 1 payload, little-endian:
//   u32 frameCount | f64 frameTime | u8 hasToes | u8 loops
//   string name, convention, unitName | u8 upAxis ('X'|'Y'|'Z') | u8 upNegative
//   f64 unitScale, turnDegrees, maxTurnDegrees, heightMetres
//   i32 sourceJoints, sourceEndSites, sourceChannels
//   16 strings mapping (drawing joint order) | 2 strings toe mapping (right, left)
//   f32 array points: frameCount x kClipPoints x 3 (metres, +Y up)
// Strings are a u64 length and the bytes. A reader refuses anything else (wrong sizes, trailing
// bytes, non-finite numbers, counts over the limits) with an Error.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/motion/Clip.hpp>

namespace puppet::motion {

inline constexpr std::string_view kClipMagic = "PUPCLIP";
inline constexpr std::uint32_t kClipFileVersion = 1;
// 30 minutes at 120 fps: a clip file of at most 47 MB, which a kiosk loads without trouble.
inline constexpr std::uint32_t kMaxClipFrames = 216'000;
inline constexpr std::uint64_t kMaxClipFileBytes =
    std::uint64_t{kMaxClipFrames} * kClipPoints * 12 + (1u << 20);

// The invariants every clip keeps (counts, finite positions, positive frame time).
Status validate(const Clip& clip);

std::vector<std::uint8_t> encodeClip(const Clip& clip);
Result<Clip> decodeClip(std::span<const std::uint8_t> file);

Status saveClip(const Clip& clip, const std::filesystem::path& path);
Result<Clip> loadClip(const std::filesystem::path& path);

}  // namespace puppet::motion
