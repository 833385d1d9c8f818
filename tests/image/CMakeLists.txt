puppet_test(image_tests LABEL unit
  SOURCES ReadTest.cpp PngTransparencyTest.cpp PageTest.cpp FigureTest.cpp
  DEPS puppet::image)
