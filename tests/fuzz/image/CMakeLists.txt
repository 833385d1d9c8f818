# A photo's bytes as the kiosk's simulated camera and `puppet annotate` read them (fuzz preset
# only): the header checks, the JPEG end-of-image walk and the decoder behind them.
puppet_fuzzer(photo_fuzzer SOURCES PhotoFuzzer.cpp DEPS puppet::image)
