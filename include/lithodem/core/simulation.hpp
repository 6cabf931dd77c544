/// \file simulation.hpp
/// \brief Forwarding header: lithodem::simulation lives in scene/simulation.hpp. Kept so that
/// programs written against the earlier layout compile unchanged; it also brings
/// contact::linear and contact::linear_rolling (contact/linear.hpp), which it offered then.
// lithodem: forwarding header
#ifndef LITHODEM_CORE_SIMULATION_HPP
#define LITHODEM_CORE_SIMULATION_HPP

#include <lithodem/contact/linear.hpp>
#include <lithodem/scene/simulation.hpp>

#endif
