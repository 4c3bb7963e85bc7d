# CTest server_layers: the include arrows between server/ folders, which must form no circle.
# Run as cmake -DSERVER_DIR=<repo>/server -P check_server_layers.cmake; fails naming each file that
# includes a folder its own folder may not see, and each ApiError (an HTTP status) in server/app.
#
#   folder   may include (besides itself)
#   http     -
#   auth     http
#   stream   http
#   jobs     http
#   net      http stream            (net/detail/ is part of net)
#   app      stream jobs            (the domain: no HTTP, no routes)
#   api      http auth stream jobs net app
# server/main.cpp wires everything and may include any folder.
cmake_minimum_required(VERSION 3.25)
set(allowed_http "")
set(allowed_auth "http")
set(allowed_stream "http")
set(allowed_jobs "http")
set(allowed_net "http;stream")
set(allowed_app "stream;jobs")
set(allowed_api "http;auth;stream;jobs;net;app")
set(folders http auth stream jobs net app api)

set(failures "")
set(checked 0)
foreach(folder IN LISTS folders)
  file(GLOB_RECURSE files "${SERVER_DIR}/${folder}/*.hpp" "${SERVER_DIR}/${folder}/*.cpp")
  foreach(file IN LISTS files)
    math(EXPR checked "${checked} + 1")
    file(RELATIVE_PATH rel "${SERVER_DIR}/.." "${file}")
    file(STRINGS "${file}" includes REGEX "^[ \t]*#[ \t]*include[ \t]+\"server/")
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]+\"server/([^/\"]+)/.*$" "\\1" target "${line}")
      if(target STREQUAL folder)
        continue()
      endif()
      if(NOT target IN_LIST allowed_${folder})
        string(APPEND failures "  ${rel}: ${line} (${folder}/ may include only: ${allowed_${folder}})\n")
      endif()
    endforeach()
    if(folder STREQUAL "app")
      file(STRINGS "${file}" statuses REGEX "ApiError")
      foreach(line IN LISTS statuses)
        string(APPEND failures "  ${rel}: ${line} (the domain throws app/errors.hpp, not HTTP statuses)\n")
      endforeach()
    endif()
  endforeach()
endforeach()

if(checked EQUAL 0)
  message(FATAL_ERROR "server_layers: no files under ${SERVER_DIR}")
endif()
if(failures)
  message(FATAL_ERROR "server_layers: includes against the layer order (docs/architecture.md):\n${failures}")
endif()
message(STATUS "server_layers: ${checked} files, every include follows the layer order")
