# A project outside depthnav that uses the installed package, as a C++ engine would:
#   cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=<install prefix> && cmake --build B
cmake_minimum_required(VERSION 3.25)
project(depthnav_consumer LANGUAGES CXX)

find_package(depthnav 0.1 CONFIG REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE depthnav::depthnav)
