# libFuzzer targets for the motion readers (built by the fuzz preset only).
puppet_fuzzer(fuzz_bvh SOURCES BvhFuzzer.cpp DEPS puppet::motion)
puppet_fuzzer(fuzz_clip_file SOURCES ClipFileFuzzer.cpp DEPS puppet::motion)
