# coefficients_to_json(TEXT JSON): writes the key = value coefficient set TEXT
# (weathering/coefficient_file.hpp) as the JSON object that examples/common/coefficient_json.hpp
# reads, so that a test can run a program on the same set in both formats. Included by the
# -P scripts of tests/lab_programs and tests/weathering.
function(coefficients_to_json text json)
  file(STRINGS "${text}" _lines REGEX "^[a-z_0-9]+ = ")
  set(_json "{}")
  foreach(_l IN LISTS _lines)
    string(REGEX MATCH "^([a-z_0-9]+) = (.*)$" _m "${_l}")
    if(CMAKE_MATCH_1 STREQUAL "name")
      string(JSON _json SET "${_json}" name "\"${CMAKE_MATCH_2}\"")
    else()
      string(JSON _json SET "${_json}" "${CMAKE_MATCH_1}" "${CMAKE_MATCH_2}")
    endif()
  endforeach()
  file(WRITE "${json}" "${_json}\n")
endfunction()
