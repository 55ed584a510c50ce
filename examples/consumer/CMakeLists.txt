# A separate project that uses an installed snowglobe exactly as a user would:
#   cmake -S examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.25)
project(snowglobe_consumer LANGUAGES CXX)
find_package(snowglobe CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE snowglobe::snowglobe)
