puppet_test(image_tests LABEL unit
  SOURCES ReadTest.cpp PageTest.cpp FigureTest.cpp
  DEPS puppet::image)
