cmake_minimum_required(VERSION 3.18)
project(pose_nb LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# NB_STATIC: libnanobind linked into the module; -O3 and no -ffast-math, as the others
nanobind_add_module(pose_nb NB_STATIC pose_nb.cpp)
target_compile_options(pose_nb PRIVATE -O3)
