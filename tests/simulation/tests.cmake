# Tests of simulation/ (dexpbd_test(<path> <libs>) from tests/CMakeLists.txt).
