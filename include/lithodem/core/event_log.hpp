/// \file event_log.hpp
/// \brief Forwarding header: the scene's breakage log lives in scene/event_log.hpp. Kept so
/// that programs written against the earlier layout compile unchanged.
// lithodem: forwarding header
#ifndef LITHODEM_CORE_EVENT_LOG_HPP
#define LITHODEM_CORE_EVENT_LOG_HPP

#include <lithodem/scene/event_log.hpp>

#endif
