# Tree lint (tests/lint/check_tree.py): no tracked file holds an absolute
# path of a developer's machine or dates itself by when it was written. Skipped
# (exit 77) outside a git checkout. The self-test checks the patterns on
# made-up lines, so a loosened pattern fails even on a clean tree.
add_test(NAME lint.tree COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_tree.py ${PROJECT_SOURCE_DIR})
set_tests_properties(lint.tree PROPERTIES LABELS lint SKIP_RETURN_CODE 77 TIMEOUT 120)
add_test(NAME lint.self_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_tree.py --self-test)
set_tests_properties(lint.self_test PROPERTIES LABELS lint TIMEOUT 60)
