# SPDX-License-Identifier: MIT
# Stands in for a report test whose tool was not found at configure time, so that the test fails
# with the reason instead of passing or disappearing. Usage: cmake -DMESSAGE=... -P missing_tool.cmake
message(FATAL_ERROR "${MESSAGE}")
