# Parsers of the device layer on hostile input (fuzz preset only).
puppet_fuzzer(gallery_entry_fuzzer SOURCES GalleryEntryFuzzer.cpp DEPS puppet::storage)
puppet_fuzzer(evemu_fuzzer SOURCES EvemuFuzzer.cpp DEPS puppet::touch)
puppet_fuzzer(input_events_fuzzer SOURCES InputEventsFuzzer.cpp DEPS puppet::touch)
puppet_fuzzer(mjpeg_fuzzer SOURCES MjpegFuzzer.cpp DEPS puppet::camera)
puppet_fuzzer(button_script_fuzzer SOURCES ButtonScriptFuzzer.cpp DEPS puppet::buttons)
