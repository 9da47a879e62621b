"""Named events with callbacks: the plumbing of the model's events.

:class:`EventSource` is a mixin that keeps, for each event name, a list of callbacks
called in registration order, and removes a listener from every event in one call (as
napari's ``disconnect_events``). What the events mean, and when they are emitted, is
the owner's (:class:`hcvis.model.Model`).
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

__all__ = ["EventSource"]


class EventSource:
    """Callbacks by event name. Call :meth:`_init_events` in ``__init__``.

    ``_event_kind`` names the events in the error for an unknown name
    (``"unknown model event 'drag': choose one of ..."``).
    """

    _event_kind = "event"
    _callbacks: dict[str, list[Callable[[Any], Any]]]

    def _init_events(self, names: Sequence[str]) -> None:
        self._callbacks = {name: [] for name in names}

    def on(self, event: str, callback: Callable[[Any], Any]) -> None:
        """Call ``callback(event)`` whenever ``event`` happens (for a model, one of
        :data:`hcvis.model.EVENTS`)."""
        self._event_list(event).append(callback)

    def off(self, event: str, callback: Callable[[Any], Any]) -> None:
        """Stop calling ``callback`` for ``event`` (no error if it was not registered)."""
        callbacks = self._event_list(event)
        if callback in callbacks:
            callbacks.remove(callback)

    def disconnect(self, listener: Any) -> None:
        """Stop calling ``listener`` and every method of it, for every event.

        One call unsubscribes a painter, a window or a tool from everything it
        registered (as napari's ``disconnect_events``); no list of event names to keep
        in step. No error if nothing of ``listener`` was registered.
        """
        for callbacks in self._callbacks.values():
            callbacks[:] = [c for c in callbacks
                            if c is not listener and getattr(c, "__self__", None) is not listener]

    def _event_list(self, event: str) -> list[Callable[[Any], Any]]:
        try:
            return self._callbacks[event]
        except KeyError:
            raise ValueError(
                f"unknown {self._event_kind} {event!r}: choose one of {', '.join(self._callbacks)}"
            ) from None

    def _call(self, event: str, payload: Any) -> None:
        """Call every callback of ``event`` with ``payload``, in registration order."""
        callbacks = self._callbacks[event]
        for callback in list(callbacks):
            if callback in callbacks:  # skip one removed by an earlier callback
                callback(payload)
