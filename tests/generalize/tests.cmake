# Tests of generalize/ (dexpbd_test(<path> <libs>) from tests/CMakeLists.txt).
