#pragma once

// Small text helpers for the line-based formats we read (camera paths, kiosk scripts, mapping
// files), for the extension lists EGL and OpenGL ES report, and for the tools' messages.

#include <string>
#include <string_view>
#include <vector>

namespace puppet {

// `s` without leading and trailing spaces, tabs and carriage returns.
std::string_view trim(std::string_view s);

// The fields of a line: the runs between spaces and tabs (none for a blank line).
std::vector<std::string_view> fields(std::string_view line);

// Whether all of `s` is one finite number (std::from_chars: no sign '+', no spaces).
bool parseFinite(std::string_view s, double& value);

// Whether the space-separated `list` names `token` whole ("EGL_KHR_image" is not in
// "EGL_KHR_image_base"). A null list names nothing.
bool hasToken(const char* list, std::string_view token);

// "what: message", or the message alone when it already names `what` (loaders' and writers'
// messages start with the file they read or write).
std::string about(std::string_view what, std::string_view message);

}  // namespace puppet
