#include <cmath>

#include <puppet/drivers/Gestures.hpp>

namespace puppet::drivers {

const char* name(GestureKind kind) {
    switch (kind) {
        case GestureKind::Tap:
            return "tap";
        case GestureKind::LongPress:
            return "long-press";
        case GestureKind::DragStart:
            return "drag-start";
        case GestureKind::DragMove:
            return "drag-move";
        case GestureKind::DragEnd:
            return "drag-end";
        case GestureKind::Cancel:
            return "cancel";
    }
    return "unknown";
}

GestureRecognizer::GestureRecognizer(EventLoop& loop, GestureConfig config)
    : config_(config), longPressTimer_(loop, [this] { onLongPress(); }) {}

void GestureRecognizer::emit(GestureKind kind, float x, float y, Instant t) {
    if (handler_) {
        handler_(Gesture{kind, x, y, startX_, startY_, t, t - downAt_});
    }
}

void GestureRecognizer::onLongPress() {
    if (state_ == State::Pending) {
        state_ = State::LongPressed;
        emit(GestureKind::LongPress, lastX_, lastY_, downAt_ + config_.longPress);
    }
}

void GestureRecognizer::onContact(const TouchContact& c) {
    if (state_ == State::Idle) {
        if (c.phase == ContactPhase::Down) {
            state_ = State::Pending;
            primaryId_ = c.trackingId;
            primarySlot_ = c.slot;
            startX_ = lastX_ = c.x;
            startY_ = lastY_ = c.y;
            downAt_ = c.time;
            longPressTimer_.startAt(c.time + config_.longPress);
        }
        return;
    }
    if (c.slot != primarySlot_ || c.trackingId != primaryId_) {
        return;  // another finger
    }
    switch (c.phase) {
        case ContactPhase::Down:
            return;  // cannot happen for the tracked id
        case ContactPhase::Move: {
            lastX_ = c.x;
            lastY_ = c.y;
            const bool beyond = std::hypot(c.x - startX_, c.y - startY_) > config_.slop;
            if ((state_ == State::Pending || state_ == State::LongPressed) && beyond) {
                longPressTimer_.stop();
                state_ = State::Dragging;
                emit(GestureKind::DragStart, c.x, c.y, c.time);
            } else if (state_ == State::Dragging) {
                emit(GestureKind::DragMove, c.x, c.y, c.time);
            }
            return;
        }
        case ContactPhase::Up: {
            longPressTimer_.stop();
            const State was = state_;
            state_ = State::Idle;
            if (was == State::Dragging) {
                emit(GestureKind::DragEnd, c.x, c.y, c.time);
            } else if (was == State::Pending && c.time - downAt_ <= config_.tapMaxDuration &&
                       std::hypot(c.x - startX_, c.y - startY_) <= config_.slop) {
                emit(GestureKind::Tap, startX_, startY_, c.time);
            } else if (was == State::Pending && c.time - downAt_ >= config_.longPress) {
                // Lifted after the threshold but before the loop ran the timer (a busy frame):
                // still a long-press.
                emit(GestureKind::LongPress, lastX_, lastY_, downAt_ + config_.longPress);
            }
            return;
        }
        case ContactPhase::Cancel:
            longPressTimer_.stop();
            state_ = State::Idle;
            emit(GestureKind::Cancel, c.x, c.y, c.time);
            return;
    }
}

}  // namespace puppet::drivers
