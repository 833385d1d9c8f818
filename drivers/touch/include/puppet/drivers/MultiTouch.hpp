#pragma once

// The multitouch protocol B state machine (Documentation/input/multi-touch-protocol.rst): slots
// selected by ABS_MT_SLOT carry ABS_MT_TRACKING_ID (-1 lifts the contact) and positions that
// persist until changed; SYN_REPORT closes a frame. After SYN_DROPPED (the kernel's buffer
// overran) every record up to the next SYN_REPORT is discarded and the slots are resynchronised
// from the device's current state (EVIOCGMTSLOTS), or, with no way to ask, every contact is
// cancelled and slots are ignored until they start a new contact. Devices without ABS_MT_SLOT are
// read as single-touch (ABS_X/ABS_Y/BTN_TOUCH) in slot 0. Coordinates here are device units.
//
// Per-record work allocates nothing: slot storage and the change list are sized at construction.

#include <cstdint>
#include <linux/input.h>
#include <span>
#include <string>
#include <vector>

#include <puppet/drivers/Clock.hpp>

namespace puppet::drivers {

struct AbsRange {
    int minimum = 0;
    int maximum = 0;
    int resolution = 0;  // units per mm, 0 if unknown
};

// What a touch device reports, from its evdev description.
struct TouchCaps {
    std::string name;
    bool multitouch = false;  // protocol B (has ABS_MT_SLOT)
    int slots = 1;
    AbsRange x;  // ABS_MT_POSITION_X, or ABS_X for single-touch
    AbsRange y;
    bool direct = true;  // INPUT_PROP_DIRECT: a touchscreen, not a touchpad
};

// The device's state, as the kernel holds it (for the resync after SYN_DROPPED).
struct MtSlotState {
    int trackingId = -1;
    int x = 0;
    int y = 0;
};
struct MtSnapshot {
    int currentSlot = 0;
    std::vector<MtSlotState> slots;
};

// Asks the device for its current state; fills `out.slots` (already sized to the slot count).
class MtStateQuery {
public:
    virtual ~MtStateQuery() = default;
    virtual bool query(MtSnapshot& out) = 0;
};

enum class ContactPhase { Down, Move, Up, Cancel };
const char* name(ContactPhase phase);

struct ContactChange {
    ContactPhase phase = ContactPhase::Down;
    int slot = 0;
    int trackingId = -1;
    int x = 0;  // device units
    int y = 0;
    Instant time{};
};

class MtStateMachine {
public:
    explicit MtStateMachine(const TouchCaps& caps);

    // Feeds one record. Returns true when it closed a frame with at least one change; the
    // changes are then in changes() until the next feed(). `query` may be null.
    bool feed(const input_event& ev, MtStateQuery* query);
    std::span<const ContactChange> changes() const { return changes_; }

    // Cancels every active contact (the device went away). Returns true if there were any; the
    // Cancel changes are then in changes().
    bool cancelAll(Instant time);
    // Starts from the device's state (after opening it) without reporting changes.
    void adopt(const MtSnapshot& snapshot);

    int activeContacts() const;
    struct Stats {
        std::uint64_t frames = 0;
        std::uint64_t dropped = 0;     // SYN_DROPPED seen
        std::uint64_t resyncs = 0;     // resynchronised from a query
        std::uint64_t discarded = 0;   // records discarded while dropping
        std::uint64_t outOfRange = 0;  // records for slots beyond the device's count
        std::uint64_t protocolA = 0;   // SYN_MT_REPORT seen (unsupported)
    };
    const Stats& stats() const { return stats_; }

private:
    struct Slot {
        int id = -1;  // committed
        int x = 0;
        int y = 0;
        int nextId = -1;  // pending until SYN_REPORT
        int nextX = 0;
        int nextY = 0;
        bool touched = false;
    };
    void touch(Slot& s);
    void commit(Instant time);
    void resync(MtStateQuery* query, Instant time);

    TouchCaps caps_;
    std::vector<Slot> slots_;
    std::vector<int> touchedSlots_;  // slots changed in the current frame
    std::vector<ContactChange> changes_;
    MtSnapshot snapshot_;
    int current_ = 0;  // -1: an out-of-range slot is selected
    bool dropping_ = false;
    int syntheticId_ = 0;  // tracking ids for single-touch devices
    Stats stats_;
};

// A CLOCK_MONOTONIC timestamp of an input_event (the driver sets EVIOCSCLOCKID).
Instant eventTime(const input_event& ev);
input_event makeEvent(Instant t, std::uint16_t type, std::uint16_t code, std::int32_t value);

}  // namespace puppet::drivers
