# One set of .lcm files generates C++ (header-only), Python (into the roadprofile package, without
# an __init__.py of its own) and Java (a jar for lcm-spy).
file(GLOB RP_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)

lcm_wrap_types(CPP_HEADERS rp_cpp_headers ${RP_LCM_FILES})
lcm_add_library(roadprofile_lcmtypes CPP ${rp_cpp_headers})
target_include_directories(roadprofile_lcmtypes INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)

# Python: lcm-gen directly, because lcm_wrap_types writes a package __init__.py even with
# --python-no-init, and python/roadprofile/__init__.py is ours.
set(rp_python_sources "")
foreach(lcm_file ${RP_LCM_FILES})
  get_filename_component(type_name ${lcm_file} NAME_WE)
  list(APPEND rp_python_sources ${PROJECT_SOURCE_DIR}/python/roadprofile/${type_name}.py)
endforeach()
add_custom_command(
  OUTPUT ${rp_python_sources}
  COMMAND lcm-gen --python --python-no-init --ppath ${PROJECT_SOURCE_DIR}/python ${RP_LCM_FILES}
  DEPENDS ${RP_LCM_FILES}
  COMMENT "lcm-gen: Python types into python/roadprofile")
add_custom_target(roadprofile_lcmtypes_python ALL DEPENDS ${rp_python_sources})

lcm_wrap_types(JAVA_SOURCES rp_java_sources DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/java ${RP_LCM_FILES})
add_jar(roadprofile_lcmtypes_jar
  SOURCES ${rp_java_sources}
  INCLUDE_JARS lcm-java
  OUTPUT_NAME roadprofile_lcmtypes
  OUTPUT_DIR ${CMAKE_BINARY_DIR}/java)
