# SPDX-License-Identifier: MIT
# A ctest test's command that must exit 0 and print a line matching EXPECT, run as
#   cmake -DEXPECT=REGEX -P expect_output.cmake -- COMMAND [ARG...]
# (ctest's PASS_REGULAR_EXPRESSION alone ignores the exit code, so a command that printed the line
# and then crashed would pass). The command's output is echoed, for --output-on-failure and for the
# test's FAIL_REGULAR_EXPRESSION. The arguments reach the command as a CMake list, so none may hold
# a ';'.
cmake_minimum_required(VERSION 3.20)
if(NOT DEFINED EXPECT)
  message(FATAL_ERROR "expect_output.cmake: pass -DEXPECT=REGEX")
endif()
set(command "")
set(after_separator FALSE)
math(EXPR last "${CMAKE_ARGC} - 1")
foreach(i RANGE ${last})
  if(after_separator)
    list(APPEND command "${CMAKE_ARGV${i}}")
  elseif(CMAKE_ARGV${i} STREQUAL "--")
    set(after_separator TRUE)
  endif()
endforeach()
if(NOT command)
  message(FATAL_ERROR "expect_output.cmake: no command after --")
endif()
execute_process(COMMAND ${command} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc STREQUAL "0")
  message(FATAL_ERROR "expect_output.cmake: ${command} exited with ${rc}")
endif()
if(NOT out MATCHES "${EXPECT}")
  message(FATAL_ERROR "expect_output.cmake: the output of ${command} has no match for ${EXPECT}")
endif()
