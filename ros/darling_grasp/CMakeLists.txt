# The darling_grasp package: the two node executables (built by cargo from the
# repository's Cargo.toml), the launch files, parameter files and the URDF.
#
#   colcon build                      # in a workspace that holds this repository
#   ros2 run darling_grasp feasibility_node
#   ros2 launch darling_grasp demo.launch.py
#
# The executables find the URDF through the install tree at run time
# (<prefix>/share/darling_grasp), never through a path of the build machine.
cmake_minimum_required(VERSION 3.16)
project(darling_grasp NONE)

find_package(ament_cmake REQUIRED)

# The real path, so cargo sees the same sources as a build in the checkout.
get_filename_component(DARLING_REPO "${CMAKE_CURRENT_SOURCE_DIR}/../.." REALPATH)
find_program(CARGO cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)
# cargo's target directory: the build space by default; pass
# -DDARLING_CARGO_TARGET_DIR=<repo>/target to share a developer's incremental build.
set(DARLING_CARGO_TARGET_DIR "${CMAKE_CURRENT_BINARY_DIR}/cargo"
  CACHE PATH "cargo target directory for the node executables")
set(DARLING_NODES feasibility_node gripper_sim_node)

set(cargo_bins)
set(built)
foreach(node IN LISTS DARLING_NODES)
  list(APPEND cargo_bins --bin ${node})
  list(APPEND built "${DARLING_CARGO_TARGET_DIR}/release/${node}")
endforeach()

# Always run cargo: it decides itself what is out of date.
add_custom_target(darling_grasp_nodes ALL
  COMMAND ${CMAKE_COMMAND} -E env "CARGO_TARGET_DIR=${DARLING_CARGO_TARGET_DIR}"
    ${CARGO} build --release --manifest-path "${DARLING_REPO}/Cargo.toml" ${cargo_bins}
  WORKING_DIRECTORY "${DARLING_REPO}"
  COMMENT "cargo build --release ${cargo_bins}"
  USES_TERMINAL
  VERBATIM)

install(PROGRAMS ${built} DESTINATION lib/${PROJECT_NAME})
install(DIRECTORY "${DARLING_REPO}/launch" "${DARLING_REPO}/config" "${DARLING_REPO}/urdf"
  DESTINATION share/${PROJECT_NAME})

ament_package()
