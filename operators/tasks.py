"""Long work without freezing Blender: a modal operator runs the part that needs no
Blender data in a thread, shows its progress in the status bar and the window's progress
cursor, and can be cancelled with Esc, after which nothing has changed."""

import threading
import time

import bpy

from .common import guarded


class _Job:
    """The thread's side: the work, and its result or error (the operator may be freed
    while the thread runs, after Esc; the thread then only fills this object)."""

    def __init__(self, work):
        self.work, self.result, self.error = work, None, None

    def __call__(self):
        try:
            self.result = self.work()
        except BaseException as exc:  # reported on the main thread
            self.error = exc


class BackgroundTask:
    """Mixin for an Operator: :meth:`start` runs ``work()`` (no bpy inside) in a thread,
    then ``finish(context, result)`` on Blender's main thread. Without a window (scripts,
    ``blender -b``) the work runs at once."""

    label = "Working"

    def start(self, context, work, finish):
        if context.window is None or bpy.app.background:
            result = guarded(self, work)
            return result if isinstance(result, set) else guarded(self, finish, context,
                                                                   result)
        self._finish = finish
        self._job = _Job(work)
        self._thread = threading.Thread(target=self._job, daemon=True)
        self._thread.start()
        self._t0 = time.monotonic()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.25, window=context.window)
        wm.modal_handler_add(self)
        context.workspace.status_text_set(f"volplot: {self.label}…  (Esc to cancel)")
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC":
            self._end(context)
            self.report({"WARNING"}, f"{self.label} cancelled; nothing was changed")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if self._thread.is_alive():
            elapsed = time.monotonic() - self._t0
            context.workspace.status_text_set(
                f"volplot: {self.label}… {elapsed:.0f} s  (Esc to cancel)")
            return {"PASS_THROUGH"}
        self._end(context)
        if self._job.error is not None:
            return guarded(self, _raise, self._job.error)
        return guarded(self, self._finish, context, self._job.result)

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)


def _raise(exc):
    raise exc
