# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
#
# Passed by tools/build_ros_sources.sh as CMAKE_PROJECT_INCLUDE, so CMake includes it
# right after the project() of every package built from ../shared/ros-jazzy-src.
# In the interface packages (those with msg/, srv/ or action/), rosidl_generate_interfaces()
# runs only the generators that rclpy uses: the C code, its type supports (fastrtps_c,
# introspection_c and the rosidl_typesupport_c dispatch), the type descriptions and the
# Python bindings. The C++ ones (rosidl_generator_cpp, rosidl_typesupport_cpp,
# rosidl_typesupport_fastrtps_cpp, rosidl_typesupport_introspection_cpp) are left out:
# they are registered by every message package found (the wheels' geometry_msgs,
# std_msgs, ... export them), nothing here uses C++ messages of these packages, and
# they were half of the build time. Nothing in the sources is changed.
if(EXISTS "${PROJECT_SOURCE_DIR}/msg" OR EXISTS "${PROJECT_SOURCE_DIR}/srv"
    OR EXISTS "${PROJECT_SOURCE_DIR}/action")
  # rosidl_cmake's config is included once: its rosidl_generate_interfaces() is defined
  # now, and the definition below (which CMake keeps the first one of as
  # _rosidl_generate_interfaces) stays in force when the package finds rosidl_cmake.
  find_package(rosidl_cmake REQUIRED)
  if(NOT COMMAND _rosidl_generate_interfaces)
    macro(rosidl_generate_interfaces)
      set(_c_only_extensions "${AMENT_EXTENSIONS_rosidl_generate_idl_interfaces}")
      list(FILTER AMENT_EXTENSIONS_rosidl_generate_idl_interfaces EXCLUDE REGEX
        "^rosidl_(generator_cpp|typesupport_cpp|typesupport_fastrtps_cpp|typesupport_introspection_cpp):")
      message(STATUS "rosidl generators (C and Python only): "
        "${AMENT_EXTENSIONS_rosidl_generate_idl_interfaces}")
      _rosidl_generate_interfaces(${ARGN})
      set(AMENT_EXTENSIONS_rosidl_generate_idl_interfaces "${_c_only_extensions}")
    endmacro()
  endif()
endif()
