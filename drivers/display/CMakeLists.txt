# Displays: the interface, the null display, the fallback chain and the KMS logic that runs
# anywhere (puppet::display); headless EGL (puppet::display_headless, PUPPET_HAVE_EGL); DRM/KMS
# + GBM + EGL (puppet::display_kms, PUPPET_HAVE_KMS); every backend this build has behind one
# factory (puppet::display_all); the video exporters (puppet::export, export/).
puppet_library(display
  SOURCES src/Display.cpp src/Factory.cpp src/NullDisplay.cpp src/Rotation.cpp
    kms/src/KmsLogic.cpp kms/src/Presenter.cpp
  PUBLIC_DEPS puppet::base glm::glm)

if(PUPPET_HAVE_EGL)
  puppet_library(display_headless
    SOURCES headless/src/HeadlessDisplay.cpp
    PUBLIC_DEPS puppet::display
    PRIVATE_DEPS PkgConfig::EGL PkgConfig::GLESV2)
endif()

if(PUPPET_HAVE_KMS)
  puppet_library(display_kms
    SOURCES kms/src/KmsDisplay.cpp kms/src/DrmDevice.cpp
    PUBLIC_DEPS puppet::display
    PRIVATE_DEPS PkgConfig::LIBDRM PkgConfig::GBM PkgConfig::EGL PkgConfig::GLESV2)
endif()

puppet_library(display_all SOURCES src/Backends.cpp PUBLIC_DEPS puppet::display)
foreach(backend headless kms)
  if(TARGET puppet_display_${backend})
    target_link_libraries(puppet_display_all PUBLIC puppet::display_${backend})
    string(TOUPPER ${backend} up)
    target_compile_definitions(puppet_display_all PRIVATE PUPPET_DISPLAY_${up}=1)
  endif()
endforeach()

add_subdirectory(export)
