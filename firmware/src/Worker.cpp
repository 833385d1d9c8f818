#include <exception>
#include <pthread.h>

#include <puppet/base/Log.hpp>
#include <puppet/firmware/Worker.hpp>

namespace puppet::firmware {

Worker::Worker(std::string name) : name_(std::move(name)) {
    thread_ = std::thread([this] { run(); });
    const std::string shortName = name_.substr(0, 15);  // the kernel's limit
    pthread_setname_np(thread_.native_handle(), shortName.c_str());
}

Worker::~Worker() {
    {
        const std::lock_guard lock(mutex_);
        stop_ = true;
        pending_ -= queue_.size();
        queue_.clear();
    }
    wake_.notify_all();
    thread_.join();
}

void Worker::submit(Job job, Failed failed) {
    {
        const std::lock_guard lock(mutex_);
        queue_.push_back({std::move(job), std::move(failed)});
        ++pending_;
    }
    wake_.notify_one();
}

void Worker::submitUrgent(Job job, Failed failed) {
    {
        const std::lock_guard lock(mutex_);
        queue_.push_front({std::move(job), std::move(failed)});
        ++pending_;
    }
    wake_.notify_one();
}

void Worker::drain() {
    std::unique_lock lock(mutex_);
    idle_.wait(lock, [this] { return pending_.load() == 0 || stop_; });
}

void Worker::run() {
    while (true) {
        Entry e;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
            if (stop_) {
                return;
            }
            e = std::move(queue_.front());
            queue_.pop_front();
        }
        std::string what;
        try {
            e.job();
        } catch (const std::exception& ex) {
            what = ex.what();
            what = what.empty() ? "an exception" : what;
        } catch (...) {
            what = "an unknown exception";
        }
        if (!what.empty()) {
            ++failures_;
            log::error(name_, "job failed: " + what);
            if (e.failed) {
                try {
                    e.failed(what);
                } catch (...) {
                    log::error(name_, "a job's failure handler threw too");
                }
            }
        }
        e = {};  // its captures go before the job counts as done
        {
            const std::lock_guard lock(mutex_);
            --pending_;
        }
        idle_.notify_all();
    }
}

}  // namespace puppet::firmware
