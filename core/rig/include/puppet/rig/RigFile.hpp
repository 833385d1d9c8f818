#pragma once

// The rig file: one versioned, checksummed binary container (puppet/base/BinaryIO.hpp) holding
// the whole rig, textures as PNG. ARAP factorizations are not stored: load() recomputes them
// (a few ms per mesh). A truncated, corrupt, hostile or future-version file is refused with an
// Error naming what is wrong; the loader never trusts a count, an index or an image header.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/rig/Rig.hpp>

namespace puppet::rig {

inline constexpr std::string_view kRigMagic = "PUPRIG";
inline constexpr std::uint32_t kRigFileVersion = 1;
inline constexpr std::uint64_t kMaxRigFileBytes = 512u << 20;

struct LoadOptions {
    bool factorize = true;  // recompute the ARAP data (off: inspection only, e.g. rig-show)
};

// The file's bytes (header + payload).
Result<std::vector<std::uint8_t>> encode(const Rig& rig);
Result<Rig> decode(std::span<const std::uint8_t> file, const LoadOptions& options = {});

Status save(const Rig& rig, const std::filesystem::path& path);
Result<Rig> load(const std::filesystem::path& path, const LoadOptions& options = {});

}  // namespace puppet::rig
