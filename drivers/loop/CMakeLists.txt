# The one event loop the kiosk runs: poll() over file descriptors (camera buffers, GPIO line
# events, evdev, DRM page flips, timerfd, eventfd wake-ups), timers on a monotonic clock (a fake
# clock in tests), RAII file descriptors and the backend registry every device kind uses.
puppet_library(loop
  SOURCES src/UniqueFd.cpp src/Clock.cpp src/EventLoop.cpp src/EventFd.cpp src/TimerFd.cpp
          src/Device.cpp
  PUBLIC_DEPS puppet::base Threads::Threads)
