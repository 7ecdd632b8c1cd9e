# A project outside depthnav that uses the installed package, as a C++ engine would:
#   cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=<install prefix> && cmake --build B
# -DDEPTHNAV_COMPONENTS=core,view: find_package(... COMPONENTS core view), consumer links
# depthnav::core alone and consumer_view depthnav::view; none: depthnav::depthnav (everything).
cmake_minimum_required(VERSION 3.25)
project(depthnav_consumer LANGUAGES CXX)

set(DEPTHNAV_COMPONENTS "" CACHE STRING "depthnav components to ask for, comma-separated (none: all)")
string(REPLACE "," ";" DEPTHNAV_COMPONENTS "${DEPTHNAV_COMPONENTS}")
if(DEPTHNAV_COMPONENTS)
  find_package(depthnav 0.1 CONFIG REQUIRED COMPONENTS ${DEPTHNAV_COMPONENTS})
  add_executable(consumer consumer.cpp)
  target_link_libraries(consumer PRIVATE depthnav::core)
  if("view" IN_LIST DEPTHNAV_COMPONENTS)
    add_executable(consumer_view consumer_view.cpp)
    target_link_libraries(consumer_view PRIVATE depthnav::view)
  endif()
else()
  find_package(depthnav 0.1 CONFIG REQUIRED)
  add_executable(consumer consumer.cpp)
  target_link_libraries(consumer PRIVATE depthnav::depthnav)
endif()
