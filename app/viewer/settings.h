// The viewer's settings that persist between runs: the sampling and display controls, not the
// lens (which belongs to the scene). Stored as `key value` lines in
// $XDG_CONFIG_HOME/fdof/viewer.conf (else ~/.config/fdof/viewer.conf). A scripted run neither
// reads nor writes them, so that scripts and tests are reproducible.
#pragma once
#include <string>

#include "app/viewer/ui.h"

namespace fdof::view {

// The settings file's path ("" if neither XDG_CONFIG_HOME nor HOME is set).
std::string settings_path();
// Text form of the persistent controls, and back: unknown keys and bad values are skipped, so
// a file from another version never stops the viewer.
std::string format_settings(const ViewerControls& controls);
void parse_settings(const std::string& text, ViewerControls& controls);
// Loads from / saves to settings_path(); a failure to save is returned as a message ("" = saved).
void load_settings(ViewerControls& controls);
std::string save_settings(const ViewerControls& controls);

}  // namespace fdof::view
