# Tests of the readers and writers (src/io).
vbnoise_add_test(test_ply test_ply.cpp)
vbnoise_add_test(test_text test_text.cpp)
vbnoise_add_test(test_off test_off.cpp)
vbnoise_add_test(test_las test_las.cpp)
vbnoise_add_test(test_pcd test_pcd.cpp)
vbnoise_add_test(test_write_ply test_write_ply.cpp)
vbnoise_add_test(test_point_io test_point_io.cpp)
vbnoise_add_test(test_scan_configuration test_scan_configuration.cpp)
