#pragma once

// Per-frame and per-drawing code does not throw: it returns a Result the caller must look at.

#include <cstdint>
#include <string>
#include <utility>

#include <tl/expected.hpp>

namespace puppet {

enum class Errc {
    InvalidArgument,  // a caller passed something out of range
    ParseError,       // a text or binary file does not follow its format
    Corrupt,          // a checksum or an invariant of stored data does not hold
    Unsupported,      // a valid file of a version or kind we do not read
    TooLarge,         // input beyond a safety limit (file size, joints, frames, pixels)
    NotFound,         // a file, device or named item is missing
    IoError,          // the operating system refused a read or a write
    NoFigure,         // a drawing in which no usable figure was found
    BadImage,         // a photo that cannot be used (too dark, blurred, no page, ...)
    DeviceError,      // a device failed or went away
    Cancelled,        // stopped at its caller's request (a signal, a stop callback)
    Internal,         // a bug: an invariant of our own code
};

// Why a photo was refused, in terms of what the person at the camera can change (the kiosk
// picks its picture by it; the message is for people who read). A refused drawing is
// Errc::NoFigure and needs no more than that.
enum class Refusal : std::uint8_t {
    None,
    TooDark,  // more light
    Blurred,  // hold still, let the camera focus
    NoPage,   // lay a sheet of paper under the camera
};

struct Error {
    Errc code = Errc::Internal;
    std::string message;
    Refusal refusal = Refusal::None;
};

template <class T>
using Result = tl::expected<T, Error>;

// Result<void> for operations that only succeed or fail.
using Status = tl::expected<void, Error>;

inline tl::unexpected<Error> fail(Errc code, std::string message) {
    return tl::unexpected<Error>(Error{code, std::move(message)});
}

// A photo refused for `why` (Errc::BadImage).
inline tl::unexpected<Error> refuse(Refusal why, std::string message) {
    return tl::unexpected<Error>(Error{Errc::BadImage, std::move(message), why});
}

const char* name(Errc code);

}  // namespace puppet

// Returns the error of `expr` (a Status or a Result) from the enclosing function, which returns
// a Status or a Result.
#define PUPPET_TRY(expr)                                          \
    do {                                                          \
        if (auto puppetTry_ = (expr); !puppetTry_) {              \
            return tl::unexpected(std::move(puppetTry_).error()); \
        }                                                         \
    } while (false)

// `auto& var` = the value of the Result `expr`, or its error returned from the enclosing
// function. Several statements (it declares `var` and `var##Try_` in the enclosing block): use
// it only as a statement of its own in a braced block.
#define PUPPET_TRY_ASSIGN(var, expr)                         \
    auto var##Try_ = (expr);                                 \
    if (!var##Try_) {                                        \
        return tl::unexpected(std::move(var##Try_).error()); \
    }                                                        \
    auto& var = *var##Try_
