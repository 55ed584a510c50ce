# Relocatable CMake package: find_package(snowglobe CONFIG REQUIRED) and
# target_link_libraries(app snowglobe::snowglobe).
include(CMakePackageConfigHelpers)
set(SNOWGLOBE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/snowglobe)

install(EXPORT snowglobeTargets NAMESPACE snowglobe:: DESTINATION ${SNOWGLOBE_CMAKE_DIR})
configure_package_config_file(cmake/snowglobeConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/snowglobeConfig.cmake
  INSTALL_DESTINATION ${SNOWGLOBE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/snowglobeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/cmake/FindGMP.cmake
  ${CMAKE_CURRENT_SOURCE_DIR}/cmake/FindMPFR.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/snowglobeConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/snowglobeConfigVersion.cmake
  DESTINATION ${SNOWGLOBE_CMAKE_DIR})
