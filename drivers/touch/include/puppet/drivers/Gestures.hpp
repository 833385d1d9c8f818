#pragma once

// Tap, drag and long-press from the first finger down (the primary contact; other fingers are
// ignored until it lifts). Distances are display pixels, times come from the events (the
// device's CLOCK_MONOTONIC stamps) and the long-press is a Timer on the loop at down + longPress,
// so a FakeClock drives it in tests.
//
//   down --(moves > slop)--> DragStart, DragMove..., DragEnd on up
//     \--(held longPress without moving > slop)--> LongPress (a drag may still follow)
//     \--(up within tapMaxDuration, never beyond slop)--> Tap
//   a cancelled contact (device gone, lost events) ends any of these with Cancel.

#include <functional>

#include <puppet/drivers/Clock.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/MultiTouch.hpp>

namespace puppet::drivers {

struct GestureConfig {
    float slop = 16.0f;  // pixels a finger may wander and still tap or long-press
    Duration tapMaxDuration = std::chrono::milliseconds(350);
    Duration longPress = std::chrono::milliseconds(650);
};

// One contact in display coordinates.
struct TouchContact {
    ContactPhase phase = ContactPhase::Down;
    int slot = 0;
    int trackingId = -1;
    float x = 0;  // display pixels
    float y = 0;
    Instant time{};
};

enum class GestureKind { Tap, LongPress, DragStart, DragMove, DragEnd, Cancel };
const char* name(GestureKind kind);

struct Gesture {
    GestureKind kind = GestureKind::Tap;
    float x = 0;  // where the finger is now, display pixels
    float y = 0;
    float startX = 0;  // where it came down
    float startY = 0;
    Instant time{};
    Duration duration{};  // since it came down
};
using GestureHandler = std::function<void(const Gesture&)>;

class GestureRecognizer {
public:
    GestureRecognizer(EventLoop& loop, GestureConfig config);
    void setHandler(GestureHandler handler) { handler_ = std::move(handler); }
    void onContact(const TouchContact& contact);
    bool tracking() const { return state_ != State::Idle; }

private:
    enum class State { Idle, Pending, LongPressed, Dragging };
    void emit(GestureKind kind, float x, float y, Instant t);
    void onLongPress();

    GestureConfig config_;
    GestureHandler handler_;
    State state_ = State::Idle;
    int primaryId_ = -1;
    int primarySlot_ = -1;
    float startX_ = 0, startY_ = 0;
    float lastX_ = 0, lastY_ = 0;
    Instant downAt_{};
    Timer longPressTimer_;
};

}  // namespace puppet::drivers
