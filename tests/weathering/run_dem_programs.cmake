# Runs one smoke case of dem_programs.cmake. -DCASE=series|calibrate -DWORK_DIR=...
# series: -DSERIES=... -DCOEFFICIENTS=...; calibrate: -DCALIBRATE=... -DPARAMS=... -DCOEFFICIENTS=...
include("${CMAKE_CURRENT_LIST_DIR}/../support/coefficients_to_json.cmake")
cmake_minimum_required(VERSION 3.21)
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

function(run_ok out_var)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY "${WORK_DIR}" OUTPUT_VARIABLE _out ERROR_VARIABLE _err
                  RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "${ARGN} failed (exit ${_rc}):\n${_out}${_err}")
  endif()
  set(${out_var} "${_out}" PARENT_SCOPE)
endfunction()

function(expect_less what a b)
  if(NOT a LESS b)
    message(FATAL_ERROR "${what}: expected ${a} < ${b}")
  endif()
endfunction()

if(CASE STREQUAL "series")
  run_ok(_out ${SERIES} --rock basalt --coefficients ${COEFFICIENTS} --particles 300 --seed 1 --times 0,10 --out s)
  file(STRINGS "${WORK_DIR}/s/series.csv" _lines)
  list(LENGTH _lines _n)
  if(NOT _n EQUAL 3)
    message(FATAL_ERROR "series.csv: ${_n} lines, expected the header and two rows")
  endif()
  list(GET _lines 0 _header)
  set(_expect "time_ka,E_dem_Pa,E_analytic_Pa,nu_dem,nu_analytic,sigma_c_dem_Pa,sigma_c_analytic_Pa,sigma_t_dem_Pa,sigma_t_analytic_Pa")
  if(NOT _header STREQUAL _expect)
    message(FATAL_ERROR "series.csv header is '${_header}', expected '${_expect}'")
  endif()
  list(GET _lines 1 _r0)
  list(GET _lines 2 _r1)
  string(REPLACE "," ";" _r0 "${_r0}")
  string(REPLACE "," ";" _r1 "${_r1}")
  # Columns: 1 E_dem, 3 nu_dem, 5 sigma_c_dem, 7 sigma_t_dem.
  foreach(_col 1 5 7)
    list(GET _r0 ${_col} _a)
    list(GET _r1 ${_col} _b)
    expect_less("DEM column ${_col} at 10 ka below 0 ka" "${_b}" "${_a}")
  endforeach()
  list(GET _r0 3 _nu0)
  list(GET _r1 3 _nu1)
  expect_less("DEM nu rises from 0 to 10 ka" "${_nu0}" "${_nu1}")
  # The falls against Eqs. (1)-(3): from 0 to 10 ka E falls by 48 %, sigma_t by 47 %,
  # sigma_c by 33 %. With the calibrated set the DEM follows them: over the sample seeds 1-5 at
  # 300 discs E falls 0.97-1.02 x and sigma_t 0.95-1.00 x as much, so each must fall by
  # 0.75-1.25 x as much. sigma_c of so small a sample depends on the realisation of the
  # (chaotic) preparation: 0.57-1.38 x over seeds 1-5; the test asks that it falls, 0.25-1.75 x
  # as much; the quantitative check is the 10,000-disc series (docs/weathering.md, section 10).
  # 150 discs (2 layers, 4 diameters wide) is too small for these ratios: over seeds 1-4 E fell
  # 0.98-1.30 x, nu reached 1.26 at 10 ka, and at seed 1 a fragment of the 10 ka compression
  # left the detection domain. CMake has no floating-point arithmetic: the program writes the
  # ratios (series.json).
  file(READ "${WORK_DIR}/s/series.json" _j)
  foreach(_spec "E|0.75|1.25" "sigma_t|0.75|1.25" "sigma_c|0.25|1.75")
    string(REPLACE "|" ";" _spec "${_spec}")
    list(GET _spec 0 _q)
    list(GET _spec 1 _lo)
    list(GET _spec 2 _hi)
    string(JSON _x GET "${_j}" fall_dem_over_analytic ${_q})
    if(NOT (_x GREATER _lo AND _x LESS _hi))
      message(FATAL_ERROR "${_q}: the DEM's fall from 0 to 10 ka is ${_x} x that of Eqs. (1)-(3), expected ${_lo}-${_hi}")
    endif()
  endforeach()
  foreach(_f series.json series_details.csv analytic.csv fig14.svg fig15.svg fig16/first_ucs_t0ka.svg
             fig16/last_ucs_t10ka.svg fig16/first_tension_t0ka.svg curves/ucs_t10ka.csv sample.ckpt)
    if(NOT EXISTS "${WORK_DIR}/s/${_f}")
      message(FATAL_ERROR "weathering_series did not write ${_f}")
    endif()
  endforeach()
  # --jobs 2 runs the four tests side by side from the saved sample: the same numbers, bit for bit.
  run_ok(_out2 ${SERIES} --rock basalt --coefficients ${COEFFICIENTS} --times 0,10 --load-sample s/sample.ckpt
         --jobs 2 --out s2)
  foreach(_f series.csv curves/ucs_t10ka.csv curves/tension_t0ka.csv)
    execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${WORK_DIR}/s/${_f}" "${WORK_DIR}/s2/${_f}"
                    RESULT_VARIABLE _diff)
    if(NOT _diff EQUAL 0)
      message(FATAL_ERROR "weathering_series --jobs 2 wrote another ${_f} than --jobs 1")
    endif()
  endforeach()
  # The same coefficient set as JSON (what weathering_params and the lab programs read too):
  # the same series.
  coefficients_to_json("${COEFFICIENTS}" "${WORK_DIR}/set.json")
  run_ok(_out3 ${SERIES} --rock basalt --coefficients ${WORK_DIR}/set.json --times 0,10
         --load-sample s/sample.ckpt --out s3)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${WORK_DIR}/s/series.csv" "${WORK_DIR}/s3/series.csv"
                  RESULT_VARIABLE _diff)
  if(NOT _diff EQUAL 0)
    message(FATAL_ERROR "weathering_series with the coefficient set as JSON wrote another series.csv")
  endif()
  message(STATUS "weathering series: E, sigma_c, sigma_t fall and nu rises from 0 to 10 ka; --jobs 2 and the set as JSON give the same")

elseif(CASE STREQUAL "calibrate")
  # Seed 4: on the 100-disc realisation of seed 1 the 12 ka runs of study (d) below fail
  # inside their E window (nu 1.35) and leave Eq. (9) no positive slope to fit, which
  # calibrate refuses (k_1 > 0); seeds 2 and 4 give a usable quick study.
  run_ok(_out ${CALIBRATE} --quick --seed 4 --out c)
  foreach(_f coefficients.txt fit_report.json study.csv calibration.svg)
    if(NOT EXISTS "${WORK_DIR}/c/${_f}")
      message(FATAL_ERROR "calibrate did not write ${_f}:\n${_out}")
    endif()
  endforeach()
  # The times the set supports depend on the fitted ks/kn range, which varies between sample
  # realisations (the 100-disc preparation is chaotic): ask the report for them. A 100-disc
  # sample's nu may need a ks/kn outside the quick study's 0.4-0.7 at every time; then the set
  # supports no time, and weathering_params must say so (exit 2, the law and its range).
  file(READ "${WORK_DIR}/c/fit_report.json" _report)
  string(JSON _t_hi GET "${_report}" supported_time_ka basalt 1)
  string(JSON _t_lo GET "${_report}" supported_time_ka basalt 0)
  if(_t_lo LESS _t_hi)
    run_ok(_json ${PARAMS} --rock basalt --time ${_t_hi} --coefficients ${WORK_DIR}/c/coefficients.txt)
    string(JSON _name GET "${_json}" coefficients)
    if(NOT _name MATCHES "^lithodem-100discs")
      message(FATAL_ERROR "weathering_params used the set '${_name}', expected the calibrated one")
    endif()
    string(JSON _rt GET "${_json}" round_trip_max_relative_error)
    expect_less("round trip of the calibrated set" "${_rt}" "1e-14")
    string(JSON _kn GET "${_json}" kn_N_per_m)
    expect_less("kn of the calibrated set is positive" "0" "${_kn}")
    # The rhyolite's Rt/Rc (2e-4 to 1e-6) lies below the quick study's Rt/Rc range (0.03-0.1), which
    # the set records: its chain may support no time (the domain guard, docs/weathering.md).
    string(JSON _r_lo GET "${_report}" supported_time_ka rhyolite 0)
    string(JSON _r_hi GET "${_report}" supported_time_ka rhyolite 1)
    if(_r_lo LESS _r_hi)
      run_ok(_json12 ${PARAMS} --rock rhyolite --time ${_r_hi} --coefficients ${WORK_DIR}/c/coefficients.txt)
    endif()
    set(_what "coefficient file accepted by weathering_params")
  else()
    execute_process(COMMAND ${PARAMS} --rock basalt --time 6 --coefficients ${WORK_DIR}/c/coefficients.txt
                    RESULT_VARIABLE _rc ERROR_VARIABLE _err OUTPUT_QUIET)
    if(NOT _rc EQUAL 2 OR NOT _err MATCHES "outside the range of Eq\\. \\([0-9]+\\).*supported range is empty")
      message(FATAL_ERROR "a set that supports no time: weathering_params gave exit ${_rc} and '${_err}'")
    endif()
    set(_what "set supports no time at this realisation, and weathering_params says so")
  endif()
  # --jobs 2 from the same sample: the same coefficient file.
  run_ok(_out2 ${CALIBRATE} --quick --seed 4 --load-sample c/sample.ckpt --jobs 2 --out c2)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${WORK_DIR}/c/coefficients.txt"
                  "${WORK_DIR}/c2/coefficients.txt" RESULT_VARIABLE _diff)
  if(NOT _diff EQUAL 0)
    message(FATAL_ERROR "calibrate --jobs 2 fitted another set than --jobs 1")
  endif()
  # Study (d): Rt/Rc around the chain of the shipped set (--path-chain prior: whatever this
  # realisation's quick fit supports) at 12 ka; without an explicit --strength-ratios its two
  # runs replace the grid (c) in the fit of Eq. (9) and are listed in study.csv.
  run_ok(_out3 ${CALIBRATE} --quick --seed 4 --load-sample c/sample.ckpt --out c3 --path-times 12
         --path-rho-factors 0.5,2 --path-prior ${COEFFICIENTS} --path-chain prior --path-tension)
  file(STRINGS "${WORK_DIR}/c3/study.csv" _path_rows REGEX "^path,")
  list(LENGTH _path_rows _np)
  if(NOT _np EQUAL 2)
    message(FATAL_ERROR "calibrate --path-times: ${_np} rows of study (d) in study.csv, expected 2:\n${_out3}")
  endif()
  file(READ "${WORK_DIR}/c3/fit_report.json" _report3)
  string(JSON _pts GET "${_report3}" eq9_compressive quality_k_d50sq points)
  if(NOT _pts EQUAL 2)
    message(FATAL_ERROR "calibrate --path-times: Eq. (9) fitted to ${_pts} points, expected the 2 of study (d)")
  endif()
  # --path-tension: one direct tension test at the chain's micro-parameters, and Eq. (7) is
  # fitted to it alone (not to study (b)'s two runs).
  string(JSON _t7 GET "${_report3}" eq7_tensile quality_sigma_t_Pa points)
  file(STRINGS "${WORK_DIR}/c3/study.csv" _pt_rows REGEX "^path-tensile,")
  list(LENGTH _pt_rows _npt)
  if(NOT _t7 EQUAL 1 OR NOT _npt EQUAL 1)
    message(FATAL_ERROR "calibrate --path-tension: ${_npt} path-tensile rows and Eq. (7) fitted to ${_t7} points, expected 1 and 1")
  endif()
  # --from-study refits from an earlier study.csv without a DEM run: the same set, bit for bit
  # (study.csv keeps 17 digits).
  run_ok(_out4 ${CALIBRATE} --quick --seed 4 --from-study ${WORK_DIR}/c/study.csv --out c4)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${WORK_DIR}/c/coefficients.txt"
                  "${WORK_DIR}/c4/coefficients.txt" RESULT_VARIABLE _diff4)
  if(NOT _diff4 EQUAL 0)
    message(FATAL_ERROR "calibrate --from-study c/study.csv fitted another set than the study itself:\n${_out4}")
  endif()
  # Study (d) with --path-chain prior --path-tension needs no tension run beforehand: with only
  # the ks/kn rows of an earlier study, Eq. (7) waits for (d)'s own tension run.
  file(STRINGS "${WORK_DIR}/c/study.csv" _ratio_rows REGEX "^ratio,")
  file(STRINGS "${WORK_DIR}/c/study.csv" _study_header LIMIT_COUNT 1)
  list(JOIN _ratio_rows "\n" _ratio_text)
  file(WRITE "${WORK_DIR}/ratio_rows.csv" "${_study_header}\n${_ratio_text}\n")
  run_ok(_out8 ${CALIBRATE} --quick --seed 4 --load-sample c/sample.ckpt --from-study ${WORK_DIR}/ratio_rows.csv
         --out c8 --path-times 12 --path-rho-factors 0.5,2 --path-prior ${COEFFICIENTS} --path-chain prior
         --path-tension)
  file(READ "${WORK_DIR}/c8/fit_report.json" _report8)
  string(JSON _t8 GET "${_report8}" eq7_tensile quality_sigma_t_Pa points)
  if(NOT _t8 EQUAL 1)
    message(FATAL_ERROR "calibrate --from-study (ks/kn rows only) --path-tension: Eq. (7) fitted to ${_t8} points, expected 1")
  endif()
  # --compressive-runs series: Eq. (9) fitted to the compression runs of a series_details.csv
  # alone, and Eq. (7) to its tension runs (along the chain). The three rows lie on
  # sigma_c d50^2/Rt = 2e-3 - 3e-4 ln(Rt/Rc), sigma_t = Rt/(1600 d50^2), and (for
  # --elastic-runs below) E/kn = (2.5e-3/d50)(r + 0.17)/(r + 0.53) and
  # nu = (0.67 - 0.1 r)/(1 + 2.5 r) at r = ks/kn = 0.85, 0.7, 0.55 (d50 = 1.3 mm; the values
  # were computed from these laws to 17 digits), so the fits must return those coefficients.
  file(WRITE "${WORK_DIR}/synthetic_series_details.csv"
       "time_ka,kn_N_per_m,ks_over_kn,Rt_N,Rc_N,E_dem_Pa,nu_dem,sigma_c_dem_Pa,sigma_t_dem_Pa,"
       "E_tension_dem_Pa,ucs_quasi_static,tension_quasi_static,ucs_s,tension_s\n"
       "0,3e10,0.85,70000,23333333.333333332,42642140468.22743,0.18720000000000003,155024853.72579563,25887573.964497045,3e10,1,1,100,10\n"
       "5,3e10,0.7,50000,50000000,40806754221.38837,0.21818181818181823,120483035.0205515,18491124.26035503,3e10,1,1,100,10\n"
       "12,3e10,0.55,35000,350000000,38461538461.53847,0.25894736842105265,98644126.57144965,12943786.982248522,3e10,1,1,100,10\n")
  run_ok(_out5 ${CALIBRATE} --quick --seed 4 --from-study ${WORK_DIR}/c/study.csv,${WORK_DIR}/synthetic_series_details.csv
         --compressive-runs series --out c5)
  file(READ "${WORK_DIR}/c5/fit_report.json" _report5)
  string(JSON _pts5 GET "${_report5}" eq9_compressive quality_k_d50sq points)
  string(JSON _k0 GET "${_report5}" eq9_compressive compressive_k0)
  string(JSON _k1 GET "${_report5}" eq9_compressive compressive_k1)
  string(JSON _ct GET "${_report5}" eq7_tensile tensile_c)
  string(JSON _pts7 GET "${_report5}" eq7_tensile quality_sigma_t_Pa points)
  if(NOT _pts5 EQUAL 3 OR NOT _pts7 EQUAL 3)
    message(FATAL_ERROR "--compressive-runs series: Eqs. (9) and (7) fitted to ${_pts5} and ${_pts7} points, expected the series' 3 and 3")
  endif()
  foreach(_c "k0;${_k0};1.99999999e-3;2.00000001e-3" "k1;${_k1};2.9999999e-4;3.0000001e-4" "c_t;${_ct};1599.99999;1600.00001")
    list(GET _c 0 _n)
    list(GET _c 1 _v)
    list(GET _c 2 _lo)
    list(GET _c 3 _hi)
    expect_less("--compressive-runs series: ${_n} of the synthetic series (lower bound)" "${_lo}" "${_v}")
    expect_less("--compressive-runs series: ${_n} of the synthetic series (upper bound)" "${_v}" "${_hi}")
  endforeach()
  # --elastic-runs chain: Eqs. (5) and (6) fitted to the same three rows (the chain's runs),
  # not to the quick study's ks/kn runs: the generating coefficients come back.
  run_ok(_out9 ${CALIBRATE} --quick --seed 4 --from-study ${WORK_DIR}/c/study.csv,${WORK_DIR}/synthetic_series_details.csv
         --elastic-runs chain --out c9)
  file(READ "${WORK_DIR}/c9/fit_report.json" _report9)
  string(JSON _pts9 GET "${_report9}" eq5_modulus quality_E_over_kn points)
  if(NOT _pts9 EQUAL 3)
    message(FATAL_ERROR "--elastic-runs chain: Eq. (5) fitted to ${_pts9} points, expected the series' 3")
  endif()
  foreach(_c "modulus_c;eq5_modulus;2.4999e-3;2.5001e-3" "modulus_q;eq5_modulus;-0.17001;-0.16999"
             "modulus_p;eq5_modulus;-0.53001;-0.52999" "poisson_a;eq6_poisson;0.66999;0.67001"
             "poisson_b;eq6_poisson;0.099999;0.100001" "poisson_c;eq6_poisson;2.49999;2.50001")
    list(GET _c 0 _n)
    list(GET _c 1 _eq)
    list(GET _c 2 _lo)
    list(GET _c 3 _hi)
    string(JSON _v GET "${_report9}" ${_eq} ${_n})
    expect_less("--elastic-runs chain: ${_n} of the synthetic series (lower bound)" "${_lo}" "${_v}")
    expect_less("--elastic-runs chain: ${_n} of the synthetic series (upper bound)" "${_v}" "${_hi}")
  endforeach()
  # The default (all) adds the quick study's compression runs to the same three.
  run_ok(_out6 ${CALIBRATE} --quick --seed 4 --from-study ${WORK_DIR}/c/study.csv,${WORK_DIR}/synthetic_series_details.csv --out c6)
  file(READ "${WORK_DIR}/c6/fit_report.json" _report6)
  string(JSON _pts6 GET "${_report6}" eq9_compressive quality_k_d50sq points)
  file(STRINGS "${WORK_DIR}/c/study.csv" _c_rows REGEX "^compressive,")
  list(LENGTH _c_rows _nc)
  math(EXPR _expect6 "${_nc} + 3")
  if(NOT _pts6 EQUAL _expect6)
    message(FATAL_ERROR "--compressive-runs all: Eq. (9) fitted to ${_pts6} points, expected ${_expect6}")
  endif()
  # Without a series file there is nothing to fit: an error naming the option.
  execute_process(COMMAND ${CALIBRATE} --quick --seed 4 --from-study ${WORK_DIR}/c/study.csv --compressive-runs series --out c7
                  WORKING_DIRECTORY "${WORK_DIR}" RESULT_VARIABLE _rc7 ERROR_VARIABLE _err7 OUTPUT_QUIET)
  if(_rc7 EQUAL 0 OR NOT _err7 MATCHES "--compressive-runs series.*series_details")
    message(FATAL_ERROR "--compressive-runs series without a series: exit ${_rc7}, '${_err7}'")
  endif()
  message(STATUS "calibrate --quick: ${_what}; --jobs 2 gives the same; study (d) and --path-tension run; "
                 "--from-study refits exactly; --compressive-runs series fits the series' runs alone")
else()
  message(FATAL_ERROR "run_dem_programs.cmake: unknown CASE '${CASE}'")
endif()
