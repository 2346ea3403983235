# quadtrack::net: the paper's Fig. 1 across processes (docs/commands/serve.md).
# The wire format (wire.proto, Protocol Buffers), its ZeroMQ transport and the
# link's latency histogram are quadtrack_net_wire, which needs nothing of
# quadtrack (the fuzzers link it alone); `quadtrack sim` (the robot: physics
# and a camera renderer) and `quadtrack serve` (the server: detect, filter,
# plan, walk) are quadtrack::net on top, when physics and vision are built.
find_package(Protobuf 3.21 REQUIRED)
find_package(cppzmq REQUIRED)

# The generated code goes to <build>/src/net/gen/net_wire/, included as
# <net_wire/wire.pb.h> (cmake/check_layers.py: protobuf).
set(QUADTRACK_WIRE_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen/net_wire)
file(MAKE_DIRECTORY ${QUADTRACK_WIRE_GEN})
add_custom_command(
  OUTPUT ${QUADTRACK_WIRE_GEN}/wire.pb.cc ${QUADTRACK_WIRE_GEN}/wire.pb.h
  COMMAND protobuf::protoc --cpp_out=${QUADTRACK_WIRE_GEN} -I${CMAKE_CURRENT_SOURCE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/wire.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/wire.proto protobuf::protoc
  COMMENT "protoc wire.proto")

add_library(quadtrack_net_wire STATIC wire.cpp transport.cpp latency.cpp realtime.cpp bounded_worker.cpp ${QUADTRACK_WIRE_GEN}/wire.pb.cc)
add_library(quadtrack::net_wire ALIAS quadtrack_net_wire)
target_compile_options(quadtrack_net_wire PRIVATE ${QUADTRACK_WARNINGS})
# protoc's code is not ours to warn about.
set_source_files_properties(${QUADTRACK_WIRE_GEN}/wire.pb.cc PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(quadtrack_net_wire
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  # The tests and fuzzers build messages of other versions with the generated classes.
         $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/gen>
  PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(quadtrack_net_wire PUBLIC protobuf::libprotobuf Threads::Threads PRIVATE cppzmq)

if(TARGET quadtrack_loop)
  quadtrack_library(net SOURCES
    link_config.cpp
    frame_renderer.cpp
    sim.cpp
    pilot.cpp
    serve.cpp)
  target_link_libraries(quadtrack_net PUBLIC quadtrack_loop PRIVATE quadtrack_net_wire opencv_videoio opencv_imgproc)
  # A static quadtrack::net needs its wire library at link time: exported with it.
  install(TARGETS quadtrack_net_wire EXPORT quadtrack_netTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
