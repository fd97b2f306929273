# Tests of generalize/ (dexpbd_test(<path> <libs>) from tests/CMakeLists.txt).
dexpbd_test(generalize/search_test dexpbd::generalize)
dexpbd_test(generalize/problems_test dexpbd::generalize)
dexpbd_test(generalize/generalize_planning_test dexpbd::generalize)
