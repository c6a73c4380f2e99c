# `cmake --install`: headers, the library, the CLI, the Python module (python/CMakeLists.txt) and
# a vbnoiseConfig.cmake with its version file, so that consumers can
#   find_package(vbnoise) and target_link_libraries(app PRIVATE vbnoise::vbnoise).
include(CMakePackageConfigHelpers)

set(VBNOISE_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vbnoise)
add_library(vbnoise::vbnoise ALIAS vbnoise)

install(TARGETS vbnoise vbnoise_cli EXPORT vbnoiseTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/vbnoise DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT vbnoiseTargets NAMESPACE vbnoise:: DESTINATION ${VBNOISE_CMAKE_INSTALL_DIR})

configure_package_config_file(cmake/vbnoiseConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/vbnoiseConfig.cmake
  INSTALL_DESTINATION ${VBNOISE_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vbnoiseConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vbnoiseConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/vbnoiseConfigVersion.cmake
        DESTINATION ${VBNOISE_CMAKE_INSTALL_DIR})
