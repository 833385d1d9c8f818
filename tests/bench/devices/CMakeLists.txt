if(PUPPET_HAVE_V4L2)
  puppet_benchmark(devices_bench
    SOURCES DevicesBench.cpp
    DEPS puppet::camera puppet::touch puppet::storage)
endif()
