# Tests of mapping/ (dexpbd_test(<path> <libs>) from tests/CMakeLists.txt).
