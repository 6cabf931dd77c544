# --config and config.toml of a laboratory-test program (cmake -P; see tests.cmake).
# Variables: EXE (the program), NAME (ucs or direct_tension), WORKDIR (emptied first).
cmake_minimum_required(VERSION 3.21)
foreach(_v EXE NAME WORKDIR)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "config.cmake: -D${_v}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORKDIR}")
file(MAKE_DIRECTORY "${WORKDIR}")

# Runs the program; sets <prefix>_rc, <prefix>_out and <prefix>_err.
function(_run prefix)
  execute_process(COMMAND "${EXE}" ${ARGN} WORKING_DIRECTORY "${WORKDIR}"
                  RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
  set(${prefix}_rc "${_rc}" PARENT_SCOPE)
  set(${prefix}_out "${_out}" PARENT_SCOPE)
  set(${prefix}_err "${_err}" PARENT_SCOPE)
endfunction()

# 1. A run with options off their defaults writes out/config.toml.
_run(a --particles 150 --seed 2 --quiet --snapshots 0 --damping 0.65 --out a)
if(NOT a_rc EQUAL 0)
  message(FATAL_ERROR "${NAME} --particles 150 ... failed (exit ${a_rc}):\n${a_out}${a_err}")
endif()
if(NOT EXISTS "${WORKDIR}/a/config.toml")
  message(FATAL_ERROR "${NAME} did not write a/config.toml")
endif()
file(READ "${WORKDIR}/a/config.toml" _config)
_run(v --version)
string(STRIP "${v_out}" _version_line)
# The given options, a default one (--post-peak), the version line and the commit.
foreach(_want "particles=150" "seed=2" "damping=0.65" "snapshots=0" "post-peak=" "quiet=true"
              "# ${_version_line}" "# git_commit = ")
  string(FIND "${_config}" "${_want}" _at)
  if(_at EQUAL -1)
    message(FATAL_ERROR "a/config.toml lacks '${_want}':\n${_config}")
  endif()
endforeach()

# 2. Repeated from it into another folder: the same results.
_run(b --config a/config.toml --out b)
if(NOT b_rc EQUAL 0)
  message(FATAL_ERROR "${NAME} --config a/config.toml --out b failed (exit ${b_rc}):\n"
                      "${b_out}${b_err}")
endif()
foreach(_f curve.csv bond_breaks.csv)
  file(READ "${WORKDIR}/a/${_f}" _ta)
  file(READ "${WORKDIR}/b/${_f}" _tb)
  if(NOT _ta STREQUAL _tb)
    message(FATAL_ERROR "b/${_f} differs from a/${_f}: --config did not repeat the run")
  endif()
endforeach()
file(READ "${WORKDIR}/a/summary.json" _sa)
file(READ "${WORKDIR}/b/summary.json" _sb)
foreach(_key E_Pa peak_stress_Pa strain_at_peak)
  string(JSON _va GET "${_sa}" ${_key})
  string(JSON _vb GET "${_sb}" ${_key})
  if(NOT _va STREQUAL _vb)
    message(FATAL_ERROR "summary.json ${_key}: ${_va} in a, ${_vb} in b")
  endif()
endforeach()
file(READ "${WORKDIR}/b/config.toml" _config_b)
string(FIND "${_config_b}" "particles=150" _at)
if(_at EQUAL -1)
  message(FATAL_ERROR "b/config.toml lost the options of a:\n${_config_b}")
endif()

# 3. A missing file and an unknown option are usage errors (status 2) naming the file.
_run(m --config missing.toml --out m)
if(NOT m_rc EQUAL 2 OR NOT m_err MATCHES "missing\\.toml")
  message(FATAL_ERROR "--config missing.toml: exit ${m_rc} (expected 2), stderr:\n${m_err}")
endif()
file(WRITE "${WORKDIR}/bad.toml" "particles=150\nno-such-option=3\n")
_run(u --config bad.toml --out u)
if(NOT u_rc EQUAL 2 OR NOT u_err MATCHES "no-such-option|no_such_option")
  message(FATAL_ERROR "--config bad.toml: exit ${u_rc} (expected 2), stderr:\n${u_err}")
endif()
if(EXISTS "${WORKDIR}/m" OR EXISTS "${WORKDIR}/u")
  message(FATAL_ERROR "a refused --config left an output folder")
endif()
message(STATUS "${NAME}: config.toml written (${_version_line}), repeated with --config into b: "
               "curve.csv, bond_breaks.csv and summary.json identical; missing and bad files "
               "refused with status 2")
