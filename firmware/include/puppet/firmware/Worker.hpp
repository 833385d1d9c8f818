#pragma once

// The heavy-work thread: understanding a photo, building and saving rigs, loading the gallery.
// Jobs run one at a time in submission order, off the render loop; a job hands its result back
// to the loop with EventLoop::post(), so every state change happens on the loop's thread. A
// job should not throw; if it does, the exception is caught, logged and counted, and the job's
// `failed` handler runs (on the worker's thread) so that whoever waits for the result hears of
// it (a kiosk that waits for an answer that never comes would be stuck).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace puppet::firmware {

class Worker {
public:
    using Job = std::function<void()>;
    using Failed = std::function<void(const std::string& what)>;

    explicit Worker(std::string name = "worker");
    ~Worker();  // finishes the running job, drops the queued ones, joins
    Worker(const Worker&) = delete;
    Worker& operator=(const Worker&) = delete;

    void submit(Job job, Failed failed = {});
    // Runs before every queued job (a child is waiting for it); the running job finishes first.
    void submitUrgent(Job job, Failed failed = {});
    // Jobs queued or running.
    std::size_t pending() const { return pending_.load(); }
    bool busy() const { return pending() > 0; }
    // Waits until every submitted job has finished (tests, shutdown of a session).
    void drain();
    std::uint64_t failures() const { return failures_.load(); }

private:
    void run();

    std::string name_;
    mutable std::mutex mutex_;
    std::condition_variable wake_, idle_;
    struct Entry {
        Job job;
        Failed failed;
    };
    std::deque<Entry> queue_;
    bool stop_ = false;
    std::atomic<std::size_t> pending_{0};
    std::atomic<std::uint64_t> failures_{0};
    std::thread thread_;
};

}  // namespace puppet::firmware
