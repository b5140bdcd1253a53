"""A single-threaded rclpy executor that runs ready callbacks in place, for the lockstep loop.

rclpy's `SingleThreadedExecutor` (Jazzy) rebuilds its wait set in Python for every wait,
wraps each callback in a `Task`, and wakes itself through a guard condition after every
callback, so one message costs three wait-set builds in Python. In lockstep every period
is a message round trip, so that cost bounds the loop's speed. `LeanExecutor` builds its
wait sets once and rebuilds them only when the nodes' entities change (rclpy wakes the
executor on every change), waits, and calls each ready callback directly. Most waits are
on the subscriptions, timers and guard conditions alone; services, clients and other
waitables join a full pass at least every `FULL_PASS_PERIOD`; a lean wait never lasts past the
next full pass. QoS event handlers (a node has a dozen, and they rarely have work: an
incompatible QoS offered, a deadline missed) join every `EVENT_PASS_PERIOD` only: with 16
controllers in one process they were about 170 entities added and looked at in Python at every
full pass, for events that only inform.

The executor may also busy-wait: with `busy_wait` > 0 (s of wall time, given to the
constructor or set later; `node_main.run` passes the node's `busy_wait` parameter) it first
polls the subscriptions for that long, taking a message the moment it
lands, and only then sleeps in the wait set. On a VM a sleeping process is slow to wake
and then runs on cold caches; in lockstep, where each period waits for the other process's
answer, polling buys speed with CPU (BENCHMARKS.md measures both ways). Between polls it
yields the core to any process with work. Timers and services wait until the poll ends,
so keep it to a few ms; and however fast messages come, a full pass over the wait set (no
waiting) runs at least every `FULL_PASS_PERIOD`, so a flood cannot starve a timer such as
the 2 Hz /diagnostics.

It serves what a node can hold: subscriptions, timers, services, clients, guard conditions
and waitables (QoS event handlers), with plain or `async def` callbacks that do not await
anything still pending. Callback groups do not matter with one thread; everything runs in
the thread that spins, in the order subscriptions, timers, services, clients, guard
conditions, waitables.
"""

from __future__ import annotations

import inspect
import os
import time
from typing import Any

from rclpy.event_handler import EventHandler
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities

FULL_PASS_PERIOD = 0.01  # s of wall time: the longest the busy poll may keep timers and services waiting
EVENT_PASS_PERIOD = 0.1  # s of wall time: the longest a QoS event (a warning, a count) waits for its callback


def _finish(result: Any) -> Any:
    """The value of a callback; an `async def` one is run to its end here."""
    if not inspect.iscoroutine(result):
        return result
    try:
        result.send(None)
    except StopIteration as done:
        return done.value
    result.close()
    raise RuntimeError('LeanExecutor cannot run a coroutine callback that awaits a pending future')


class _Entities:
    """The waitable entities of a set of nodes, and a wait set sized for them."""

    def __init__(self, nodes: list, extra_guards: list, context: Any) -> None:
        self.subscriptions = [s for n in nodes for s in n.subscriptions]
        self.timers = [t for n in nodes for t in n.timers]
        self.clients = [c for n in nodes for c in n.clients]
        self.services = [s for n in nodes for s in n.services]
        self.node_guards = [g for n in nodes for g in n.guards]
        self.waitables = [w for n in nodes for w in n.waitables]
        self.events = [w for w in self.waitables if isinstance(w, EventHandler)]
        self.other_waitables = [w for w in self.waitables if not isinstance(w, EventHandler)]
        self.guards = self.node_guards + extra_guards
        count = NumberOfEntities(len(self.subscriptions), len(self.guards), len(self.timers), len(self.clients),
                                 len(self.services))
        for waitable in self.waitables:
            count += waitable.get_num_entities()
        self.wait_set = _rclpy.WaitSet(count.num_subscriptions, count.num_guard_conditions, count.num_timers,
                                       count.num_clients, count.num_services, count.num_events, context.handle)
        self.lean_wait_set = _rclpy.WaitSet(len(self.subscriptions), len(self.guards), len(self.timers), 0, 0, 0,
                                            context.handle)
        self.by_subscription = {s.handle.pointer: s for s in self.subscriptions}
        self.by_timer = {t.handle.pointer: t for t in self.timers}
        self.by_client = {c.handle.pointer: c for c in self.clients}
        self.by_service = {s.handle.pointer: s for s in self.services}
        # The handles, looked up once: a node of the suite is woken several times per period, and
        # each wait adds every one of them again (rcl empties a wait set's slots as it waits).
        self._lean_handles = ([s.handle for s in self.subscriptions], [t.handle for t in self.timers],
                              [g.handle for g in self.guards])
        self._full_handles = ([c.handle for c in self.clients], [s.handle for s in self.services])

    def fill(self, full: bool, events: bool = True) -> Any:
        """The wait set to wait on, filled: everything (the QoS events only with `events`), or (full=False)
        what a busy loop needs at once."""
        wait_set = self.wait_set if full else self.lean_wait_set
        wait_set.clear_entities()
        subscriptions, timers, guards = self._lean_handles
        for add, handles in ((wait_set.add_subscription, subscriptions), (wait_set.add_timer, timers),
                             (wait_set.add_guard_condition, guards)):
            for handle in handles:
                add(handle)
        if full:
            clients, services = self._full_handles
            for handle in clients:
                wait_set.add_client(handle)
            for handle in services:
                wait_set.add_service(handle)
            for waitable in self.other_waitables + self.events if events else self.other_waitables:
                waitable.add_to_wait_set(wait_set)
        return wait_set


class LeanExecutor(Executor):
    """Waits on every entity of its nodes and runs each ready callback directly."""

    def __init__(self, *, busy_wait: float = 0.0, context: Any = None) -> None:
        super().__init__(context=context)
        self.busy_wait = busy_wait  # s of wall time to poll the subscriptions before sleeping
        self._entities: _Entities | None = None
        # Bumped by every change of the nodes' entities (rclpy calls wake() for each, from any
        # thread); the entities are rebuilt when it differs from the one they were built at.
        self._generation = 0
        self._entities_generation = -1
        self._full_pass_due = 0.0  # time.perf_counter() when timers and services must next be looked at
        self._event_pass_due = 0.0  # and when the QoS events must

    def wake(self) -> None:
        self._generation += 1
        super().wake()

    def add_node(self, node: Any) -> bool:
        added = super().add_node(node)
        self._generation += 1  # after: a wait set built meanwhile without the node is rebuilt
        return added

    def remove_node(self, node: Any) -> None:
        super().remove_node(node)
        self._generation += 1
        self._entities = None  # the wait set must not outlive the entities it points at

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self._entities = None
        return super().shutdown(timeout_sec)

    def _current_entities(self) -> _Entities:
        generation = self._generation  # read first: a change while they are built rebuilds them next time
        if self._entities is None or self._entities_generation != generation:
            self._entities = _Entities(self.get_nodes(), [self._guard, self._sigint_gc], self._context)
            self._entities_generation = generation
        return self._entities

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait up to timeout_sec (forever if None) and run every callback that is ready."""
        if self._is_shutdown:
            return
        entities = self._current_entities()
        if self._poll(entities.subscriptions):
            if time.perf_counter() < self._full_pass_due:
                return
            timeout_sec = 0.0  # messages keep coming: look at everything else, without waiting
        until_full_pass = self._full_pass_due - time.perf_counter()
        full = until_full_pass <= 0.0
        if not full:  # a lean wait lasts until the next full pass at most: an idle node wakes once more
            timeout_sec = until_full_pass if timeout_sec is None else min(timeout_sec, until_full_pass)
        events = full and self._event_pass_due <= time.perf_counter()
        wait_set = entities.fill(full, events)
        wait_set.wait(timeout_sec_to_nsec(timeout_sec))
        if full:
            self._full_pass_due = time.perf_counter() + FULL_PASS_PERIOD
        if events:
            self._event_pass_due = time.perf_counter() + EVENT_PASS_PERIOD
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        # Only what this wait set holds: a handler left out keeps the index of a wait it was in.
        looked_at = (entities.other_waitables + entities.events if events else entities.other_waitables) if full else []
        ready_waitables = [w for w in looked_at if w.is_ready(wait_set)]
        ready_guards = set(wait_set.get_ready_entities('guard_condition'))
        for pointer in wait_set.get_ready_entities('subscription'):
            self._run_subscription(entities.by_subscription[pointer])
        for pointer in wait_set.get_ready_entities('timer'):
            timer = entities.by_timer[pointer]
            if timer.handle.is_timer_ready():  # a cancelled timer can still wake the wait set
                timer.handle.call_timer()
                _finish(timer.callback())
        if full:
            for pointer in wait_set.get_ready_entities('service'):
                self._run_service(entities.by_service[pointer])
            for pointer in wait_set.get_ready_entities('client'):
                self._run_client(entities.by_client[pointer])
        for guard in entities.node_guards:
            if guard.handle.pointer in ready_guards and guard.callback is not None:
                _finish(guard.callback())
        for waitable in ready_waitables:
            _finish(waitable.execute(waitable.take_data()))

    def _poll(self, subscriptions: list[Subscription]) -> bool:
        """Take and run the first message to arrive within busy_wait; whether one came."""
        budget = self.busy_wait
        if budget <= 0.0 or not subscriptions:
            return False
        deadline = time.perf_counter() + budget
        while time.perf_counter() < deadline:
            for subscription in subscriptions:
                if self._run_subscription(subscription):
                    return True
            os.sched_yield()  # a process with work to do on this core goes first
        return False

    def spin_once_until_future_complete(self, future: Any, timeout_sec: Any = None) -> None:
        # Executor.spin_until_future_complete wakes the executor when the future completes.
        timeout = getattr(timeout_sec, 'timeout', timeout_sec)
        self.spin_once(timeout)

    @staticmethod
    def _run_subscription(subscription: Subscription) -> bool:
        """Take one message and run the callback on it; whether there was one."""
        taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        if taken is None:
            return False
        if subscription._callback_type is Subscription.CallbackType.MessageOnly:
            _finish(subscription.callback(taken[0]))
        else:
            _finish(subscription.callback(*taken))
        return True

    @staticmethod
    def _run_service(service: Any) -> None:
        request, header = service.handle.service_take_request(service.srv_type.Request)
        if header is None:
            return
        response = _finish(service.callback(request, service.srv_type.Response()))
        service.send_response(response, header)

    def _run_client(self, client: Any) -> None:
        header, response = client.handle.take_response(client.srv_type.Response)
        if header is None:
            return
        try:
            future = client.get_pending_request(header.request_id.sequence_number)
        except KeyError:
            return  # the request was withdrawn
        future._set_executor(self)
        future.set_result(response)

