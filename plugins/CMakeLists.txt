# Estimator plugins and the code they share (common/). Each subfolder with a
# CMakeLists.txt is a module; common/ comes first since plugins link it.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/common/CMakeLists.txt)
  add_subdirectory(common)
endif()
file(GLOB children RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(child ${children})
  get_filename_component(dir ${child} DIRECTORY)
  if(NOT dir STREQUAL "common")
    add_subdirectory(${dir})
  endif()
endforeach()
