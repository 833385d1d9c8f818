# Displays: the interface, the null display, the fallback chain and the KMS logic that runs
# anywhere (puppet::display); headless EGL (puppet::display_headless, PUPPET_HAVE_EGL); DRM/KMS
# + GBM + EGL (puppet::display_kms, PUPPET_HAVE_KMS); every backend this build has behind one
# factory (puppet::display_all); the video exporters (puppet::export, export/).
puppet_library(display
  SOURCES src/Display.cpp src/Factory.cpp src/NullDisplay.cpp src/Rotation.cpp
  PUBLIC_DEPS puppet::base glm::glm)

if(PUPPET_HAVE_EGL)
  puppet_library(display_headless
    SOURCES headless/src/HeadlessDisplay.cpp
    PUBLIC_DEPS puppet::display
    PRIVATE_DEPS PkgConfig::EGL PkgConfig::GLESV2)
endif()

add_subdirectory(export)
