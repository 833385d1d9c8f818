puppet_fuzzer(annotation_json_fuzz
  SOURCES AnnotationJsonFuzz.cpp
  DEPS puppet::annotation)
