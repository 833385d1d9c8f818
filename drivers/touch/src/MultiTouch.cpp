#include <algorithm>
#include <chrono>

#include <puppet/drivers/MultiTouch.hpp>

namespace puppet::drivers {

namespace {
constexpr int kMaxSlots = 64;
}

const char* name(ContactPhase phase) {
    switch (phase) {
        case ContactPhase::Down:
            return "down";
        case ContactPhase::Move:
            return "move";
        case ContactPhase::Up:
            return "up";
        case ContactPhase::Cancel:
            return "cancel";
    }
    return "unknown";
}

Instant eventTime(const input_event& ev) {
    return Instant{} + std::chrono::seconds(static_cast<std::int64_t>(ev.input_event_sec)) +
           std::chrono::microseconds(static_cast<std::int64_t>(ev.input_event_usec));
}

input_event makeEvent(Instant t, std::uint16_t type, std::uint16_t code, std::int32_t value) {
    input_event ev{};
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch());
    ev.input_event_sec = static_cast<decltype(ev.input_event_sec)>(us.count() / 1000000);
    ev.input_event_usec = static_cast<decltype(ev.input_event_usec)>(us.count() % 1000000);
    ev.type = type;
    ev.code = code;
    ev.value = value;
    return ev;
}

MtStateMachine::MtStateMachine(const TouchCaps& caps) : caps_(caps) {
    const int n = caps_.multitouch ? std::clamp(caps_.slots, 1, kMaxSlots) : 1;
    caps_.slots = n;
    const auto count = static_cast<std::size_t>(n);
    slots_.resize(count);
    touchedSlots_.reserve(count);
    // One frame can at most end and start a contact in every slot.
    changes_.reserve(2 * count);
    snapshot_.slots.resize(count);
}

void MtStateMachine::touch(Slot& s) {
    if (!s.touched) {
        s.touched = true;
        touchedSlots_.push_back(static_cast<int>(&s - slots_.data()));
    }
}

bool MtStateMachine::feed(const input_event& ev, MtStateQuery* query) {
    changes_.clear();
    const Instant t = eventTime(ev);
    if (dropping_) {
        if (ev.type == EV_SYN && ev.code == SYN_REPORT) {
            dropping_ = false;
            resync(query, t);
            return !changes_.empty();
        }
        ++stats_.discarded;
        return false;
    }
    switch (ev.type) {
        case EV_SYN:
            if (ev.code == SYN_REPORT) {
                ++stats_.frames;
                commit(t);
                return !changes_.empty();
            }
            if (ev.code == SYN_DROPPED) {
                ++stats_.dropped;
                dropping_ = true;
                // What this frame had gathered is unreliable too.
                for (const int i : touchedSlots_) {
                    Slot& s = slots_[static_cast<std::size_t>(i)];
                    s.nextId = s.id;
                    s.nextX = s.x;
                    s.nextY = s.y;
                    s.touched = false;
                }
                touchedSlots_.clear();
                return false;
            }
            if (ev.code == SYN_MT_REPORT) {
                ++stats_.protocolA;
            }
            return false;
        case EV_ABS:
            if (caps_.multitouch) {
                if (ev.code == ABS_MT_SLOT) {
                    current_ = (ev.value >= 0 && ev.value < caps_.slots) ? ev.value : -1;
                    if (current_ < 0) {
                        ++stats_.outOfRange;
                    }
                    return false;
                }
                if (ev.code != ABS_MT_TRACKING_ID && ev.code != ABS_MT_POSITION_X &&
                    ev.code != ABS_MT_POSITION_Y) {
                    return false;  // pressure, touch major, ABS_X emulation: not used
                }
                if (current_ < 0) {
                    ++stats_.outOfRange;
                    return false;
                }
                Slot& s = slots_[static_cast<std::size_t>(current_)];
                if (ev.code == ABS_MT_TRACKING_ID) {
                    s.nextId = ev.value < 0 ? -1 : ev.value;
                } else if (ev.code == ABS_MT_POSITION_X) {
                    s.nextX = ev.value;
                } else {
                    s.nextY = ev.value;
                }
                touch(s);
            } else if (ev.code == ABS_X || ev.code == ABS_Y) {
                Slot& s = slots_[0];
                (ev.code == ABS_X ? s.nextX : s.nextY) = ev.value;
                touch(s);
            }
            return false;
        case EV_KEY:
            if (!caps_.multitouch && ev.code == BTN_TOUCH) {
                Slot& s = slots_[0];
                if (ev.value != 0 && s.nextId < 0) {
                    syntheticId_ = (syntheticId_ + 1) & 0xffff;
                    s.nextId = syntheticId_;
                } else if (ev.value == 0) {
                    s.nextId = -1;
                }
                touch(s);
            }
            return false;
        default:
            return false;
    }
}

void MtStateMachine::commit(Instant time) {
    for (const int i : touchedSlots_) {
        Slot& s = slots_[static_cast<std::size_t>(i)];
        s.touched = false;
        const int oldId = s.id;
        const int newId = s.nextId;
        if (oldId >= 0 && newId != oldId) {
            // Lifted, or replaced by a new contact in the same frame: the old one ends where it
            // was last seen.
            changes_.push_back(ContactChange{ContactPhase::Up, i, oldId, s.x, s.y, time});
        }
        if (newId >= 0 && newId != oldId) {
            changes_.push_back(ContactChange{ContactPhase::Down, i, newId, s.nextX, s.nextY, time});
        } else if (newId >= 0 && (s.nextX != s.x || s.nextY != s.y)) {
            changes_.push_back(ContactChange{ContactPhase::Move, i, newId, s.nextX, s.nextY, time});
        }
        s.id = newId;
        s.x = s.nextX;
        s.y = s.nextY;
    }
    touchedSlots_.clear();
}

void MtStateMachine::resync(MtStateQuery* query, Instant time) {
    if (query && query->query(snapshot_)) {
        ++stats_.resyncs;
        for (std::size_t i = 0; i < slots_.size() && i < snapshot_.slots.size(); ++i) {
            Slot& s = slots_[i];
            const MtSlotState& k = snapshot_.slots[i];
            s.nextId = k.trackingId < 0 ? -1 : k.trackingId;
            s.nextX = k.x;
            s.nextY = k.y;
            touch(s);
        }
        current_ = (snapshot_.currentSlot >= 0 && snapshot_.currentSlot < caps_.slots)
                       ? snapshot_.currentSlot
                       : -1;
        commit(time);
        return;
    }
    // Nothing to ask: what we believe may be wrong, so end it. A finger still down keeps
    // sending positions for its slot without a tracking id, which commit() ignores.
    for (std::size_t i = 0; i < slots_.size(); ++i) {
        Slot& s = slots_[i];
        if (s.id >= 0) {
            changes_.push_back(
                ContactChange{ContactPhase::Cancel, static_cast<int>(i), s.id, s.x, s.y, time});
        }
        s.id = s.nextId = -1;
    }
}

bool MtStateMachine::cancelAll(Instant time) {
    changes_.clear();
    for (std::size_t i = 0; i < slots_.size(); ++i) {
        Slot& s = slots_[i];
        if (s.id >= 0) {
            changes_.push_back(
                ContactChange{ContactPhase::Cancel, static_cast<int>(i), s.id, s.x, s.y, time});
        }
        s = Slot{};
    }
    touchedSlots_.clear();
    dropping_ = false;
    current_ = 0;
    return !changes_.empty();
}

void MtStateMachine::adopt(const MtSnapshot& snapshot) {
    for (std::size_t i = 0; i < slots_.size(); ++i) {
        Slot& s = slots_[i];
        s = Slot{};
        if (i < snapshot.slots.size()) {
            s.id = s.nextId = snapshot.slots[i].trackingId < 0 ? -1 : snapshot.slots[i].trackingId;
            s.x = s.nextX = snapshot.slots[i].x;
            s.y = s.nextY = snapshot.slots[i].y;
        }
    }
    touchedSlots_.clear();
    current_ = (snapshot.currentSlot >= 0 && snapshot.currentSlot < caps_.slots)
                   ? snapshot.currentSlot
                   : 0;
}

int MtStateMachine::activeContacts() const {
    return static_cast<int>(
        std::count_if(slots_.begin(), slots_.end(), [](const Slot& s) { return s.id >= 0; }));
}

}  // namespace puppet::drivers
