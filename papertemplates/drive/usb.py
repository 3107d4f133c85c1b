"""USB cutters behind pyserial URLs, so the driver talks to them like to any serial port.

A Silhouette Cameo, Portrait or Curio (and a Graphtec CE6000 on USB) is a USB
printer-class device with one bulk OUT and one bulk IN endpoint, not a serial
port. Two ways to reach one:

- ``usb://silhouette``: the first Silhouette (or other Graphtec-made cutter) found;
  ``usb://VID:PID`` (hex ids, e.g. ``usb://0b4d:1137``); ``usb://VID:PID?serial=S``
  when several of the same model are plugged in. Bulk transfers through pyusb
  (the optional extra ``papertemplates[usb]``) and libusb; on Linux the kernel's
  printer driver is detached while the job runs and attached again afterwards.
- ``usb:///dev/usb/lp0``: the Linux printer-class node (kernel driver ``usblp``),
  opened as a file; answers are read from it where the kernel driver allows reads
  (bidirectional printers: the Silhouettes are).

Both look to :mod:`.driver` like pyserial ports: ``read`` / ``read_until`` with the
port's timeout, ``write`` with the write timeout, ``in_waiting``,
``reset_input_buffer``, ``flush``, ``close``. Faults in the middle of a job raise
``serial.SerialException`` (``SerialTimeoutException`` for a write timeout), which
the driver turns into its resumable errors; opening raises the project's
``PortMissing`` / ``PortPermission`` / ``PortError`` with the fix in the message
(which udev rule, which group).

Vendor and product ids, the endpoint layout, the status query (ESC ENQ, answered
on the IN endpoint) and the kernel-driver handling follow what the open
Silhouette driver inkscape-silhouette documents (silhouette/Graphtec.py,
silhouette/Transport.py, silhouette-udev.rules); no code is taken from it.
"""

from __future__ import annotations

import errno
import os
import select
import time
from dataclasses import dataclass
from pathlib import Path

import serial
from serial.serialutil import PortNotOpenError, SerialBase, SerialException, SerialTimeoutException

from .errors import PortError, PortMissing, PortPermission

#: Graphtec's USB vendor id (Silhouette machines use it), and the Cameo 5 Alpha's own
GRAPHTEC = 0x0B4D
SILHOUETTE_ALPHA = 0x3844
CUTTER_VENDORS = (GRAPHTEC, SILHOUETTE_ALPHA)
VENDOR_NAMES = {GRAPHTEC: "Graphtec", SILHOUETTE_ALPHA: "Silhouette"}

#: known models by (vendor, product), as listed by inkscape-silhouette (silhouette/Graphtec.py)
MODELS: dict[tuple[int, int], str] = {
    (GRAPHTEC, 0x1121): "Silhouette Cameo",
    (GRAPHTEC, 0x112B): "Silhouette Cameo 2",
    (GRAPHTEC, 0x112F): "Silhouette Cameo 3",
    (GRAPHTEC, 0x1137): "Silhouette Cameo 4",
    (GRAPHTEC, 0x1138): "Silhouette Cameo 4 Plus",
    (GRAPHTEC, 0x1139): "Silhouette Cameo 4 Pro",
    (GRAPHTEC, 0x1140): "Silhouette Cameo 5",
    (GRAPHTEC, 0x1141): "Silhouette Cameo 5 Plus",
    (GRAPHTEC, 0x1146): "Silhouette Cameo Pro MK II",
    (SILHOUETTE_ALPHA, 0x0001): "Silhouette Cameo 5 Alpha",
    (SILHOUETTE_ALPHA, 0x0002): "Silhouette Cameo 5 Alpha Plus",
    (GRAPHTEC, 0x1123): "Silhouette Portrait",
    (GRAPHTEC, 0x1132): "Silhouette Portrait 2",
    (GRAPHTEC, 0x113A): "Silhouette Portrait 3",
    (GRAPHTEC, 0x113F): "Silhouette Portrait 4",
    (GRAPHTEC, 0x111C): "Silhouette SD 1",
    (GRAPHTEC, 0x111D): "Silhouette SD 2",
    (GRAPHTEC, 0x110A): "Craft Robo CC200-20",
    (GRAPHTEC, 0x111A): "Craft Robo CC300-20",
}

#: longest single blocking USB or poll call (s): Ctrl-C is seen between calls
SLICE = 0.1
#: shortest wait handed to libusb (s); libusb reads a timeout of 0 as "forever"
MIN_WAIT = 0.001
#: bytes asked for per read on the printer node (usblp hands out what it has)
NODE_READ = 4096

#: the pyusb backend to use; None: pyusb's default (libusb 1.0). Tests put a fake one here.
_backend = None


def set_backend(backend) -> None:
    """Use this pyusb backend (a ``usb.backend.IBackend``) for every ``usb://`` port; None: libusb."""
    global _backend
    _backend = backend


def register() -> None:
    """Make ``usb://`` URLs known to pyserial (idempotent; pyusb is imported only when a port opens)."""
    package = __name__.rpartition(".")[0]          # papertemplates.drive, home of protocol_usb
    if package not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(package)


def model_name(vendor: int, product: int) -> str:
    """'Silhouette Cameo 4', or 'Graphtec device 0b4d:1234' for an unknown product."""
    return MODELS.get((vendor, product), f"Graphtec device {vendor:04x}:{product:04x}")


def udev_rule(vendor: int, product: int) -> str:
    """The udev rule that lets every user open this device (the one inkscape-silhouette ships)."""
    return f'SUBSYSTEM=="usb", ATTR{{idVendor}}=="{vendor:04x}", ATTR{{idProduct}}=="{product:04x}", MODE="0666"'


def permission_fix(vendor: int, product: int) -> str:
    return (f"add the udev rule '{udev_rule(vendor, product)}' to /etc/udev/rules.d/99-silhouette.rules, "
            "run 'sudo udevadm control --reload-rules && sudo udevadm trigger' and plug the cutter in again")


# ---------------------------------------------------------------- URLs

@dataclass(frozen=True)
class UsbTarget:
    """What a ``usb://`` URL names.

    kind : 'silhouette' (first cutter found), 'ids' (vendor:product), 'node' (a printer node path)
    """

    kind: str
    vendor: int | None = None
    product: int | None = None
    serial: str | None = None
    path: str | None = None


def parse_url(url: str) -> UsbTarget:
    """``usb://silhouette``, ``usb://VID:PID[?serial=S]``, ``usb:///dev/usb/lp0``; ValueError otherwise."""
    scheme, sep, rest = url.partition("://")
    if not sep or scheme.lower() != "usb":
        raise ValueError(f"expected usb://silhouette, usb://VID:PID or usb:///dev/usb/lpN, got {url!r}")
    if rest.startswith("/"):
        return UsbTarget("node", path=rest)
    where, _, query = rest.partition("?")
    serial_no = None
    for item in filter(None, query.split("&")):
        key, _, value = item.partition("=")
        if key != "serial" or not value:
            raise ValueError(f"unknown option {item!r} (the only option is serial=NUMBER)")
        serial_no = value
    if where.lower() == "silhouette":
        return UsbTarget("silhouette", serial=serial_no)
    vid, colon, pid = where.partition(":")
    try:
        vendor, product = int(vid, 16), int(pid, 16)
    except ValueError:
        vendor = product = -1
    if not colon or not (0 <= vendor <= 0xFFFF and 0 <= product <= 0xFFFF):
        raise ValueError("expected usb://silhouette or usb://VID:PID with hexadecimal ids "
                         "(e.g. usb://0b4d:1137); 'papertemplates ports' lists the cutters plugged in")
    return UsbTarget("ids", vendor, product, serial_no)


def serial_class_for_url(url: str):
    """pyserial's hook (see protocol_usb): the transport class for this URL."""
    target = parse_url(url)
    return url, (PrinterNodeSerial if target.kind == "node" else UsbSerial)


# ---------------------------------------------------------------- finding cutters

def _pyusb(url: str):
    """(usb.core, usb.util), or a one-line error naming the extra to install."""
    try:
        import usb.core
        import usb.util
    except ImportError:
        raise PortError(f"{url}: USB cutters need pyusb: pip install 'papertemplates[usb]' "
                        "(or use the printer node, usb:///dev/usb/lp0)") from None
    return usb.core, usb.util


def _all_devices(url: str) -> list:
    core, _ = _pyusb(url)
    try:
        return list(core.find(find_all=True, backend=_backend))
    except core.NoBackendError:
        raise PortError(f"{url}: pyusb finds no libusb on this computer; install it (Debian/Ubuntu: "
                        "sudo apt install libusb-1.0-0, macOS: brew install libusb), or use the printer "
                        "node usb:///dev/usb/lp0") from None


def _is_cutter(dev) -> bool:
    return int(dev.idVendor) in CUTTER_VENDORS


def _serial_number(dev, url: str) -> str | None:
    """The device's serial number string (reading it opens the device: permission errors say so)."""
    core, util = _pyusb(url)
    index = int(dev.iSerialNumber)
    if not index:
        return None
    try:
        # the language ids first, directly: pyusb's own lookup hides a permission error
        langids = util.get_langids(dev)
        return util.get_string(dev, index, langids[0]) if langids else None
    except core.USBError as exc:
        raise _open_error(url, dev, exc) from None


def _select(target: UsbTarget, url: str):
    """The pyusb Device the URL names, or PortMissing listing what was found instead."""
    devices = _all_devices(url)
    if target.kind == "silhouette":
        # known models first (a hub may enumerate an unknown Graphtec device first)
        pool = sorted((d for d in devices if _is_cutter(d)),
                      key=lambda d: (int(d.idVendor), int(d.idProduct)) not in MODELS)
        what = "Silhouette or Graphtec cutter (USB vendor 0b4d or 3844)"
    else:
        pool = [d for d in devices if int(d.idVendor) == target.vendor and int(d.idProduct) == target.product]
        what = f"USB device {target.vendor:04x}:{target.product:04x}"
    if target.serial is not None:
        found = [(d, _serial_number(d, url)) for d in pool]
        pool = [d for d, s in found if s == target.serial]
        if not pool and found:
            numbers = ", ".join(repr(s) for _, s in found)
            raise PortMissing(f"{url}: no {what} with serial number {target.serial!r} (found serial "
                              f"numbers {numbers}; 'papertemplates ports' gives each one's URL)")
    if not pool:
        others = [f"{int(d.idVendor):04x}:{int(d.idProduct):04x}" for d in devices]
        seen = f" (USB devices seen: {', '.join(others)})" if others else " (no USB devices seen at all)"
        raise PortMissing(f"{url}: no {what} found: is the cutter plugged in and switched on? "
                          f"'papertemplates ports' lists the USB cutters{seen}")
    return pool[0]


def _open_error(url: str, dev, exc: OSError) -> Exception:
    """A pyusb error (an OSError carrying libusb's errno) while opening or claiming the device,
    as the error that says what to do."""
    vendor, product = int(dev.idVendor), int(dev.idProduct)
    name = f"{model_name(vendor, product)} ({vendor:04x}:{product:04x})"
    code = exc.errno
    if code == errno.EACCES:
        return PortPermission(f"{url}: permission denied opening the {name}; {permission_fix(vendor, product)}")
    if code == errno.EBUSY:
        return PortError(f"{url}: the {name} is in use by another program (Silhouette Studio, a print "
                         "spooler such as CUPS, or another papertemplates send): close it and try again")
    if code == errno.ENODEV:
        return PortMissing(f"{url}: the {name} went away while opening it: plug it in again")
    return PortError(f"{url}: cannot open the {name} ({exc})")


@dataclass(frozen=True)
class UsbCutter:
    """A cutter found on USB, for ``papertemplates ports``.

    serial : its serial number, None when it has none; problem : why it could not be
      opened to read it ('' when it could), e.g. the permission fix
    """

    vendor: int
    product: int
    model: str
    bus: int | None
    address: int | None
    serial: str | None
    problem: str
    #: the URL that names this one cutter
    url: str

    @property
    def vendor_name(self) -> str:
        """'Graphtec 0b4d': whose USB vendor id the cutter carries."""
        return f"{VENDOR_NAMES.get(self.vendor, 'vendor')} {self.vendor:04x}"


def find_cutters() -> list[UsbCutter]:
    """Every Silhouette or Graphtec cutter on USB (PortError when pyusb or libusb is missing)."""
    url = "usb://silhouette"
    devices = [d for d in _all_devices(url) if _is_cutter(d)]
    ids = [(int(d.idVendor), int(d.idProduct)) for d in devices]
    core, util = _pyusb(url)
    out = []
    for d, (vendor, product) in zip(devices, ids, strict=True):
        try:
            serial_no, problem = _serial_number(d, url), ""
        except (PortPermission, PortError, PortMissing) as exc:
            serial_no, problem = None, str(exc).split(": ", 1)[1]
        finally:
            try:
                util.dispose_resources(d)
            except core.USBError:
                pass
        base = f"usb://{vendor:04x}:{product:04x}"
        # a serial number only where two cutters of one model would share the short URL
        unique = ids.count((vendor, product)) == 1 or serial_no is None
        out.append(UsbCutter(vendor, product, model_name(vendor, product), d.bus, d.address, serial_no,
                             problem, base if unique else f"{base}?serial={serial_no}"))
    return out


@dataclass(frozen=True)
class PrinterNode:
    """A Linux printer-class node (/dev/usb/lpN) and, from sysfs, what is behind it."""

    path: str
    vendor: int | None
    product: int | None
    model: str

    @property
    def url(self) -> str:
        return f"usb://{self.path}"


def printer_nodes(sysfs: str = "/sys/class/usbmisc", dev: str = "/dev/usb") -> list[PrinterNode]:
    """The printer nodes whose USB device is a Silhouette or Graphtec cutter (read from sysfs, no libusb)."""
    root = Path(sysfs)
    if not root.is_dir():
        return []
    out = []
    for entry in sorted(root.glob("lp*")):
        # lpN/device is the USB interface; its parent directory is the USB device
        usb_dev = (entry / "device").resolve().parent
        try:
            vendor = int((usb_dev / "idVendor").read_text().strip(), 16)
            product = int((usb_dev / "idProduct").read_text().strip(), 16)
        except (OSError, ValueError):
            continue
        if vendor not in CUTTER_VENDORS:
            continue
        out.append(PrinterNode(os.path.join(dev, entry.name), vendor, product, model_name(vendor, product)))
    return out


# ---------------------------------------------------------------- the ports

class _PacketPort(SerialBase):
    """What both USB transports share: a receive buffer and pyserial timeouts over packet reads.

    Subclasses give ``_recv(wait) -> bytes`` (one packet, b'' when nothing came
    within `wait` seconds) and ``_send(data, timeout) -> int`` (bytes taken).
    """

    _rx: bytearray
    _gone: str = ""
    #: pyserial's SerialBase sets it in __init__ without a type
    is_open: bool

    def _recv(self, wait: float) -> bytes:
        raise NotImplementedError

    def _send(self, data: bytes, timeout: float | None) -> int:
        raise NotImplementedError

    def _check(self) -> None:
        if not self.is_open:
            raise PortNotOpenError()
        if self._gone:
            raise SerialException(self._gone)

    def _lost(self, exc: Exception) -> SerialException:
        """The device is gone (unplugged, switched off): every later call fails at once too."""
        self._gone = f"the cutter is gone ({exc}): unplugged or switched off?"
        return SerialException(self._gone)

    def read(self, size: int = 1) -> bytes:
        self._check()
        deadline = None if self._timeout is None else time.monotonic() + self._timeout
        first = True
        while len(self._rx) < size:
            if deadline is None:
                wait = SLICE
            else:
                left = deadline - time.monotonic()
                if left <= 0 and not first:
                    break
                wait = min(max(left, MIN_WAIT), SLICE)
            first = False
            self._rx += self._recv(wait)
        out = bytes(self._rx[:size])
        del self._rx[:size]
        return out

    def write(self, data) -> int:
        self._check()
        data = bytes(data)
        sent = 0
        while sent < len(data):
            sent += self._send(data[sent:], self._write_timeout)
        return sent

    @property
    def in_waiting(self) -> int:
        self._check()
        self._rx += self._recv(MIN_WAIT)
        return len(self._rx)

    def reset_input_buffer(self) -> None:
        self._check()
        self._rx.clear()
        # drop what the device already sent, a bounded number of packets
        for _ in range(64):
            if not self._recv(MIN_WAIT):
                break

    def reset_output_buffer(self) -> None:
        self._check()

    @property
    def out_waiting(self) -> int:
        return 0

    def _reconfigure_port(self, *args) -> None:
        # baud rate, parity, flow control mean nothing on USB: the device paces the host itself
        pass

    def _update_break_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        return True

    @property
    def dsr(self) -> bool:
        return True

    @property
    def ri(self) -> bool:
        return False

    @property
    def cd(self) -> bool:
        return True


def _ms(seconds: float | None) -> int:
    """pyusb timeout in ms: None (wait forever) is libusb's 0; never 0 otherwise."""
    if seconds is None:
        return 0
    return max(1, round(seconds * 1000))


class UsbSerial(_PacketPort):
    """A cutter on USB through pyusb: bulk OUT for commands, bulk IN for answers."""

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        url = self._port
        core, util = self._usb = _pyusb(url)
        self._rx = bytearray()
        self._gone = ""
        dev = _select(parse_url(url), url)
        try:
            self._claim(dev, core, util)
        except core.USBError as exc:
            self._release(dev)
            raise _open_error(url, dev, exc) from None
        except PortError:
            self._release(dev)
            raise
        self.is_open = True

    def _claim(self, dev, core, util) -> None:
        """Configuration, the interface with bulk endpoints, the kernel driver out of the way."""
        self._dev, self._reattach, self._intf = dev, None, None
        try:
            cfg = dev.get_active_configuration()
        except core.USBError as exc:
            if exc.errno in (errno.EACCES, errno.EBUSY, errno.ENODEV):
                raise
            dev.set_configuration()             # unconfigured: the first (only) configuration
            cfg = dev.get_active_configuration()
        intf, ep_out, ep_in = _bulk_interface(cfg, util)
        if ep_out is None:
            raise PortError(f"{self._port}: the {model_name(int(dev.idVendor), int(dev.idProduct))} has no "
                            "bulk OUT endpoint: not a cutter?")
        number = intf.bInterfaceNumber
        try:
            active = dev.is_kernel_driver_active(number)
        except NotImplementedError:             # platforms without kernel drivers to detach
            active = False
        if active:
            # Linux binds usblp (/dev/usb/lpN) to the printer interface; it must let go while we send
            dev.detach_kernel_driver(number)
            self._reattach = number
        self._intf = number
        util.claim_interface(dev, number)
        if intf.bAlternateSetting != 0:
            dev.set_interface_altsetting(number, intf.bAlternateSetting)
        self._ep_out, self._ep_in = ep_out, ep_in
        self._in_size = int(ep_in.wMaxPacketSize) if ep_in is not None else 64

    def _release(self, dev) -> None:
        """Give back the interface, and the kernel driver its device; a failure here means the
        cutter is unplugged already, and there is nothing left to give back."""
        core, util = self._usb
        if self._intf is not None:
            try:
                util.release_interface(dev, self._intf)
            except core.USBError:
                pass
        if self._reattach is not None:
            try:
                dev.attach_kernel_driver(self._reattach)
            except (core.USBError, NotImplementedError):
                pass
        try:
            util.dispose_resources(dev)
        except core.USBError:
            pass
        self._intf = self._reattach = None

    def close(self) -> None:
        if self.is_open:
            self.is_open = False
            self._release(self._dev)

    def _recv(self, wait: float) -> bytes:
        core, _ = self._usb
        if self._ep_in is None:
            raise SerialException(f"{self._port}: this device has no bulk IN endpoint, it cannot answer; "
                                  "use a device file with handshake mode 'timed'")
        try:
            return bytes(self._dev.read(self._ep_in.bEndpointAddress, self._in_size, _ms(wait)))
        except core.USBTimeoutError:
            return b""
        except core.USBError as exc:
            raise self._lost(exc) from None

    def _send(self, data: bytes, timeout: float | None) -> int:
        core, _ = self._usb
        try:
            # one bulk transfer: libusb returns when the device acknowledged every packet,
            # so a written command has reached the device (flush has nothing left to wait for)
            n = int(self._dev.write(self._ep_out.bEndpointAddress, data, _ms(timeout)))
        except core.USBTimeoutError:
            raise SerialTimeoutException(f"Write timeout: the cutter took nothing for {timeout:g} s") from None
        except core.USBError as exc:
            raise self._lost(exc) from None
        if n <= 0:
            raise self._lost(OSError("a bulk write delivered nothing"))
        return n

    def flush(self) -> None:
        self._check()


def _bulk_interface(cfg, util):
    """(interface, bulk OUT endpoint, bulk IN endpoint or None) of the first interface with bulk OUT.

    A printer interface with both directions is preferred (a printer-class device
    may offer a one-way alternate setting first).
    """
    best = None
    for intf in cfg:
        eps = list(intf)
        bulk = [e for e in eps if util.endpoint_type(e.bmAttributes) == util.ENDPOINT_TYPE_BULK]
        out = next((e for e in bulk if util.endpoint_direction(e.bEndpointAddress) == util.ENDPOINT_OUT), None)
        inn = next((e for e in bulk if util.endpoint_direction(e.bEndpointAddress) == util.ENDPOINT_IN), None)
        if out is not None and inn is not None:
            return intf, out, inn
        if out is not None and best is None:
            best = (intf, out, None)
    return best if best is not None else (next(iter(cfg)), None, None)


class PrinterNodeSerial(_PacketPort):
    """The Linux printer-class node (``usb:///dev/usb/lp0``), opened as a file.

    Non-blocking, with poll() for the timeouts. Reads work where usblp allows them
    (bidirectional printers); on a one-way printer a read is an error that says so.
    """

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        url = self._port
        path = parse_url(url).path or ""
        self._rx = bytearray()
        self._gone = ""
        try:
            self._fd = os.open(path, os.O_RDWR | os.O_NONBLOCK | os.O_NOCTTY)
        except OSError as exc:
            raise _node_error(url, exc) from None
        self.is_open = True

    def close(self) -> None:
        if self.is_open:
            self.is_open = False
            try:
                os.close(self._fd)
            except OSError:
                pass                                # unplugged: the descriptor is dead already

    def _poll(self, events: int, wait: float | None) -> bool:
        """True when `events` are ready within `wait` s; a hung-up node (unplugged) is an OSError."""
        p = select.poll()
        p.register(self._fd, events | select.POLLERR | select.POLLHUP)
        ready = p.poll(None if wait is None else max(0, int(wait * 1000)))
        if ready and ready[0][1] & (select.POLLHUP | select.POLLERR):
            raise OSError(errno.ENODEV, "the device hung up")
        return bool(ready)

    def _recv(self, wait: float) -> bytes:
        try:
            if not self._poll(select.POLLIN, wait):
                return b""
            return os.read(self._fd, NODE_READ)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EINVAL:
                raise SerialException(f"{self._port}: this printer node cannot be read (a one-way printer "
                                      "interface): use usb://VID:PID, or a device file with handshake mode "
                                      "'timed'") from None
            raise self._lost(exc) from None

    def _send(self, data: bytes, timeout: float | None) -> int:
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                raise SerialTimeoutException(f"Write timeout: the cutter took nothing for {timeout:g} s")
            try:
                if self._poll(select.POLLOUT, SLICE if left is None else min(left, SLICE)):
                    return os.write(self._fd, data)
            except BlockingIOError:
                time.sleep(MIN_WAIT)        # ready, yet the last transfer still runs: try again shortly
                continue
            except OSError as exc:
                raise self._lost(exc) from None

    def flush(self) -> None:
        self._check()
        # usblp reports POLLOUT once its last write has reached the device
        try:
            if not self._poll(select.POLLOUT, self._write_timeout):
                raise SerialTimeoutException("Write timeout while draining the printer node")
        except OSError as exc:
            raise self._lost(exc) from None


def _node_error(url: str, exc: OSError) -> Exception:
    code = exc.errno
    if code in (errno.ENOENT, errno.ENODEV, errno.ENXIO):
        return PortMissing(f"{url}: no such printer node: is the cutter plugged in and switched on? "
                           "(ls /dev/usb/; 'papertemplates ports' lists the cutters)")
    if code == errno.EACCES:
        return PortPermission(f"{url}: permission denied; add your user to the lp group "
                              "(sudo usermod -aG lp $USER) and log in again")
    if code == errno.EBUSY:
        return PortError(f"{url}: the printer node is in use by another program (a print spooler such as "
                         "CUPS, or another papertemplates send): close it and try again")
    return PortError(f"{url}: cannot open ({exc.strerror or exc})")


__all__ = ["register", "set_backend", "parse_url", "serial_class_for_url", "find_cutters", "printer_nodes",
           "UsbSerial", "PrinterNodeSerial", "UsbTarget", "UsbCutter", "PrinterNode", "MODELS",
           "model_name", "udev_rule", "CUTTER_VENDORS"]
