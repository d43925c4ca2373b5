// The X display connection of `ararat preview` (Xlib kept apart: its macros clash with VTK's
// names). One connection is held for the whole render and handed to VTK: an X server started
// without -noreset (xvfb-run's default) resets when its last client disconnects, and a client
// connecting during the reset is refused ("bad X server connection"), so a probe that opens and
// closes a connection just before VTK opens its own fails at random.
#include <X11/Xlib.h>

namespace ararat::vtk_detail {

void* x_open_display() { return XOpenDisplay(nullptr); }

int x_display_depth(void* d) {
    Display* x = static_cast<Display*>(d);
    return x ? DefaultDepth(x, DefaultScreen(x)) : -1;
}

void x_close_display(void* d) {
    if (d) XCloseDisplay(static_cast<Display*>(d));
}

}  // namespace ararat::vtk_detail
