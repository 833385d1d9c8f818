puppet_fuzzer(rig_file_fuzz
  SOURCES RigFileFuzz.cpp
  DEPS puppet::rig)
