/// \file lithodem.hpp
/// \brief Umbrella header: everything lithodem offers. The root of single_include/lithodem.hpp.
#ifndef LITHODEM_LITHODEM_HPP
#define LITHODEM_LITHODEM_HPP

#include <lithodem/version.hpp>

#include <lithodem/core/box.hpp>
#include <lithodem/core/config.hpp>
#include <lithodem/core/energy_ledger.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/core/units.hpp>

#include <lithodem/contact/bond_envelope.hpp>
#include <lithodem/contact/concepts.hpp>
#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/contact/parallel_bond.hpp>

#include <lithodem/detect/brute_force.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/detect/concepts.hpp>
#include <lithodem/detect/rtree.hpp>

#include <lithodem/integrate/concepts.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/odeint.hpp>
#include <lithodem/integrate/symplectic_euler.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>

#include <lithodem/boundary/wall.hpp>

#include <lithodem/scene/event_log.hpp>
#include <lithodem/scene/simulation.hpp>

#include <lithodem/sample/consolidation.hpp>
#include <lithodem/sample/equilibrate.hpp>
#include <lithodem/sample/homogeneity.hpp>
#include <lithodem/sample/packing.hpp>
#include <lithodem/sample/psd.hpp>
#include <lithodem/sample/random.hpp>
#include <lithodem/sample/undercompaction.hpp>

#include <lithodem/lab/direct_tension.hpp>
#include <lithodem/lab/failure_pictures.hpp>
#include <lithodem/lab/gauges.hpp>
#include <lithodem/lab/jiang_parameters.hpp>
#include <lithodem/lab/measurements.hpp>
#include <lithodem/lab/quasi_static.hpp>
#include <lithodem/lab/rock_sample.hpp>
#include <lithodem/lab/specimen.hpp>
#include <lithodem/lab/state_archive.hpp>
#include <lithodem/lab/uniaxial_compression.hpp>

#include <lithodem/io/bond_events_csv.hpp>
#include <lithodem/io/checkpoint.hpp>
#include <lithodem/io/csv.hpp>
#include <lithodem/io/number_format.hpp>
#include <lithodem/io/packing_file.hpp>
#include <lithodem/io/progress.hpp>
#include <lithodem/io/vtk.hpp>

#include <lithodem/weathering/coefficient_file.hpp>
#include <lithodem/weathering/datasets.hpp>
#include <lithodem/weathering/fitting.hpp>
#include <lithodem/weathering/jiang_micro_parameters.hpp>
#include <lithodem/weathering/macro_laws.hpp>
#include <lithodem/weathering/macro_micro_relations.hpp>
#include <lithodem/weathering/micro_laws.hpp>
#include <lithodem/weathering/printed_micro_laws.hpp>
#include <lithodem/weathering/time_estimate.hpp>
#include <lithodem/weathering/validity.hpp>

#endif
