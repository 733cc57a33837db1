"""The OPC UA server of the gateway on asyncua, in its own asyncio thread (no rclpy).

:class:`GatewayServer` builds the address space of :mod:`.opcua_space` (one
object per circuit under ``Objects/Circuits``; analog items of type
AnalogItemType with EngineeringUnits and EURange), the security of
:func:`security_policies` (SignAndEncrypt only unless the lab switch), the
PKI folder (:class:`Pki`), the users (:mod:`.opcua_users`), and the role
checks asyncua does not make:

- asyncua's roles are Admin, User and Anonymous; every client here is a
  User (never Admin: no AddNodes, DeleteNodes, AddReferences or
  DeleteReferences, refused by the ruleset with BadUserAccessDenied);
- a client's write of ``Setpoint`` reaches :meth:`_client_write` (the
  attribute service's write is wrapped): the role is checked, then the value
  goes to the ROS side through ``backend.write_parameter`` and the node's
  answer decides the status (the old value stays on a refusal);
- a method handler gets no caller from asyncua: the ruleset, which sees
  every request with its session's user just before asyncua handles it in
  the same task, puts the user in a context variable the handler reads.

The ROS side (``opcua_node``) calls :meth:`publish` and :meth:`alarm` from its
own thread; they are handed to the loop with ``call_soon_threadsafe``.
"""

import asyncio
import contextvars
import copy
import datetime
import functools
import hashlib
import ipaddress
import logging
import os
import socket
import threading
import time
from pathlib import Path

from asyncua import Server, ua
from asyncua.common.utils import ServiceError
from asyncua.crypto import uacrypto
from asyncua.crypto import cert_gen
from asyncua.crypto.permission_rules import (ADMIN_TYPES, USER_TYPES, PermissionRuleset, User,
                                             UserRole)
from cryptography import x509
from cryptography.hazmat.primitives import serialization
from cryptography.x509.oid import ExtendedKeyUsageOID

from . import opcua_space as sp
from . import opcua_users as us

#: Validity of the server's own certificate [days].
CERT_DAYS = 5 * 365
#: The session user of the request being handled (set by the ruleset).
CURRENT_USER = contextvars.ContextVar('opcua_current_user', default=None)

_SECURE = (ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt,
           ua.SecurityPolicyType.Aes128Sha256RsaOaep_SignAndEncrypt,
           ua.SecurityPolicyType.Aes256Sha256RsaPss_SignAndEncrypt)
_VARIANT = {'double': ua.VariantType.Double, 'string': ua.VariantType.String,
            'bool': ua.VariantType.Boolean, 'string[]': ua.VariantType.String}
_KINDS = {v.name: v.kind for v in sp.CIRCUIT_VARIABLES}
_INITIAL = {'double': float('nan'), 'string': '', 'bool': False, 'string[]': []}


def security_policies(allow_insecure):
    """The endpoints offered: SignAndEncrypt only, plus security None for a lab."""
    return list(_SECURE) + ([ua.SecurityPolicyType.NoSecurity] if allow_insecure else [])


class Pki:
    """The PKI folder: ``own/`` (certs/, private/), ``trusted/certs/``, ``rejected/certs/``.

    A client certificate is admitted when the same certificate (DER bytes) is
    in ``trusted/certs/`` at the time it connects (the folder is read at every
    connection: moving a file in admits it without a restart). Any other is
    refused with BadCertificateUntrusted and stored in ``rejected/certs/`` as
    ``<common name> [<sha1 thumbprint>].der``, the way UaExpert and node-opcua
    name them.
    """

    def __init__(self, root):
        self.root = Path(root)
        self.own_cert = self.root / 'own' / 'certs' / 'server_cert.der'
        self.own_key = self.root / 'own' / 'private' / 'server_key.pem'
        self.trusted = self.root / 'trusted' / 'certs'
        self.rejected = self.root / 'rejected' / 'certs'

    def make_folders(self):
        for d in (self.own_cert.parent, self.own_key.parent, self.trusted, self.rejected,
                  self.root / 'trusted' / 'crl', self.root / 'issuers' / 'certs'):
            d.mkdir(parents=True, exist_ok=True)
        os.chmod(self.own_key.parent, 0o700)

    async def own_certificate(self, app_uri, host, days=CERT_DAYS):
        """Make the server's self-signed certificate at first start.

        Kept while its key is there, it is in its validity period and it names
        ``app_uri``; otherwise a new key and certificate (every client must then
        trust the new one). Subject alternative names: the application URI, this
        machine's host name, ``localhost``, 127.0.0.1 and ``host``.
        """
        self.make_folders()
        if self.own_key.exists() and self.own_cert.exists():
            try:
                cert = x509.load_der_x509_certificate(self.own_cert.read_bytes())
                now = datetime.datetime.now(datetime.timezone.utc)
                san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName)
                if (cert.not_valid_before_utc <= now < cert.not_valid_after_utc
                        and app_uri in san.value.get_values_for_type(
                            x509.UniformResourceIdentifier)):
                    return
            except (ValueError, x509.ExtensionNotFound):
                pass
        key = cert_gen.generate_private_key()
        names = [x509.UniformResourceIdentifier(app_uri), x509.DNSName(socket.gethostname()),
                 x509.DNSName('localhost'), x509.IPAddress(ipaddress.ip_address('127.0.0.1'))]
        try:
            ip = ipaddress.ip_address(host)
            if str(ip) != '127.0.0.1':
                names.append(x509.IPAddress(ip))
        except ValueError:
            names.append(x509.DNSName(host))
        cert = cert_gen.generate_self_signed_app_certificate(
            key, 'skintrace OPC UA gateway', {'organizationName': 'skintrace'}, names,
            [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH], days=days)
        fd = os.open(self.own_key, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        os.fchmod(fd, 0o600)
        with os.fdopen(fd, 'wb') as fh:
            fh.write(cert_gen.dump_private_key_as_pem(key))
        self.own_cert.write_bytes(cert.public_bytes(serialization.Encoding.DER))

    def _trusted_ders(self):
        out = set()
        for p in self.trusted.glob('*'):
            if p.suffix.lower() in ('.der', '.pem', '.crt'):
                try:
                    cert = uacrypto.x509_from_der(p.read_bytes()) if p.suffix.lower() == '.der' \
                        else x509.load_pem_x509_certificate(p.read_bytes())
                    out.add(uacrypto.der_from_x509(cert))
                except (ValueError, OSError):
                    continue
        return out

    def reject(self, cert):
        """Store ``cert`` in rejected/certs/; returns the path."""
        der = uacrypto.der_from_x509(cert)
        cn = cert.subject.get_attributes_for_oid(x509.OID_COMMON_NAME)
        name = (cn[0].value if cn else 'client').replace('/', '_')
        path = self.rejected / f'{name} [{hashlib.sha1(der).hexdigest()}].der'
        self.rejected.mkdir(parents=True, exist_ok=True)
        path.write_bytes(der)
        return path

    async def validate(self, cert, app_description):
        """asyncua's certificate validator: trusted, and inside its validity period."""
        now = datetime.datetime.now(datetime.timezone.utc)
        if uacrypto.der_from_x509(cert) not in self._trusted_ders():
            path = self.reject(cert)
            logging.getLogger('skintrace.opcua').warning(
                'client certificate of %s refused (not trusted); stored as %s: move it to '
                '%s to trust it', app_description.ApplicationUri, path, self.trusted)
            raise ServiceError(ua.StatusCodes.BadCertificateUntrusted)
        if not cert.not_valid_before_utc <= now <= cert.not_valid_after_utc:
            raise ServiceError(ua.StatusCodes.BadCertificateTimeInvalid)


class _UserManager:
    """asyncua user manager over the users file and the login throttle."""

    def __init__(self, gateway):
        self.g = gateway

    def get_user(self, iserver, username=None, password=None, certificate=None):
        g = self.g
        if username is None:
            if g.allow_anonymous:
                return User(role=UserRole.User, name=None)
            g.login_refused('(anonymous)', 'anonymous login is off')
            return None
        role = []

        def check():
            r = us.authenticate(g.users, username, password)
            role.append(r)
            return r is not None
        if g.throttle.attempt(username, time.monotonic(), check):
            return User(role=UserRole.User, name=username)
        g.login_refused(username, 'throttled' if not role else 'wrong user name or password')
        return None


class _Ruleset(PermissionRuleset):
    """Clients do what a User may, never what an Admin may; the user goes to CURRENT_USER."""

    def __init__(self):
        self._user = {ua.NodeId(t) for t in USER_TYPES}
        self._admin = {ua.NodeId(t) for t in ADMIN_TYPES}

    def check_validity(self, user, action_type_id, body):
        CURRENT_USER.set(user)
        if action_type_id in self._admin:
            return False
        return user is not None and user.role == UserRole.User and action_type_id in self._user


class GatewayServer:
    """The server (see the module docstring).

    Parameters
    ----------
    host, port : str, int
    circuits : list of str
        Namespaces of the circuits.
    backend : object
        ``write_parameter(circuit, name, value) -> concurrent.futures.Future`` of
        ``(ok, reason)``; ``reset_trip(circuit, reason) -> Future`` of ``(ok, message)``.
    users : dict
        From :func:`.opcua_users.load_users` (empty with ``allow_anonymous``).
    pki_dir : str
    ranges : dict
        EURange (low, high) per range setting of :data:`.opcua_space.CIRCUIT_VARIABLES`.
    allow_anonymous : bool
        Lab switch: security None and anonymous login (anonymous is an operator).
    log : callable (level, text)
    """

    def __init__(self, host, port, circuits, backend, users, pki_dir, ranges,
                 allow_anonymous=False, login_delay_s=0.25, request_timeout_s=3.0, log=None):
        self.host, self.port = host, int(port)
        self.circuits = list(circuits)
        self.backend = backend
        self.users = users
        self.pki = Pki(pki_dir)
        self.ranges = ranges
        self.allow_anonymous = bool(allow_anonymous)
        self.throttle = us.LoginThrottle(login_delay_s)
        self.request_timeout_s = float(request_timeout_s)
        self.log = log or (lambda level, text: logging.getLogger('skintrace.opcua').log(
            logging.WARNING if level == 'warn' else logging.INFO, text))
        self.refused_writes = 0
        self.refused_calls = 0
        self.nodes = {}          # circuit -> {variable name: NodeId}
        self.objects = {}        # circuit -> NodeId of the circuit object
        self._writable = {}      # NodeId -> (circuit, variable name)
        self._trackers = {}
        self._events = {}        # (event type name, emitter NodeId) -> (generator, template)
        self._loop = None
        self._thread = None
        self.server = None

    # --- start / stop (called from the node's thread) ------------------------------
    def start(self, timeout_s=30.0):
        """Start the loop thread and the server; the port it listens on."""
        ready = threading.Event()
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._run, args=(ready,), name='opcua',
                                        daemon=True)
        self._thread.start()
        ready.wait()
        fut = asyncio.run_coroutine_threadsafe(self._start(), self._loop)
        try:
            return fut.result(timeout_s)
        except BaseException:
            self.stop()
            raise

    def _run(self, ready):
        asyncio.set_event_loop(self._loop)
        self._loop.call_soon(ready.set)
        self._loop.run_forever()

    def stop(self, timeout_s=3.0):
        """Stop the server and its thread; True when it stopped in time."""
        if self._loop is None:
            return True
        if self.server is not None:
            fut = asyncio.run_coroutine_threadsafe(self.server.stop(), self._loop)
            try:
                fut.result(timeout_s)
            except Exception:  # noqa: BLE001 - stopping anyway
                pass
            self.server = None
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout_s)
        alive = self._thread.is_alive()
        if not alive:
            self._loop.close()
        self._loop = None
        return not alive

    async def _start(self):
        port = self.port or _free_port(self.host)
        app_uri = f'{sp.NAMESPACE_URI}:gateway'
        server = Server(user_manager=_UserManager(self))
        # ConditionRefresh / ConditionRefresh2 bound (off in asyncua by default); the value
        # is the Severity of the RefreshStart/RefreshEnd events
        server.iserver.bind_condition_methods = 1
        await server.init()
        server.set_endpoint(sp.endpoint_url(self.host, port))
        server.set_server_name('skintrace OPC UA gateway')
        await server.set_application_uri(app_uri)
        await self.pki.own_certificate(app_uri, self.host)
        await server.load_certificate(str(self.pki.own_cert))
        await server.load_private_key(str(self.pki.own_key))
        server.set_security_policy(security_policies(self.allow_anonymous),
                                   permission_ruleset=_Ruleset())
        tokens = [ua.UserNameIdentityToken]
        if self.allow_anonymous:
            tokens.append(ua.AnonymousIdentityToken)
        server.set_identity_tokens(tokens)
        server.set_certificate_validator(self.pki.validate)
        idx = await server.register_namespace(sp.NAMESPACE_URI)
        await self._build(server, idx)
        service = server.iserver.attribute_service
        original = service.write

        async def write(params, user=User(role=UserRole.Admin)):
            return await self._write(original, params, user)
        service.write = write
        await server.start()
        self.server, self.port = server, port
        return port

    # --- address space -------------------------------------------------------------
    async def _build(self, server, idx):
        circuits = await server.nodes.objects.add_folder(
            ua.NodeId('Circuits', idx), ua.QualifiedName('Circuits', idx))
        for ns in self.circuits:
            bname = sp.circuit_browse_name(ns)
            obj = await circuits.add_object(ua.NodeId(bname, idx), ua.QualifiedName(bname, idx))
            await obj.set_event_notifier([ua.EventNotifier.SubscribeToEvents])
            self.objects[ns] = obj.nodeid
            self.nodes[ns] = {}
            self._trackers[ns] = sp.AlarmTracker()
            for spec in sp.CIRCUIT_VARIABLES:
                nid = ua.NodeId(f'{bname}.{spec.name}', idx)
                if spec.analog:
                    await self._analog_item(server, obj, nid, idx, spec)
                else:
                    var = await obj.add_variable(
                        nid, ua.QualifiedName(spec.name, idx),
                        ua.Variant(_INITIAL[spec.kind], _VARIANT[spec.kind]))
                    await var.write_attribute(ua.AttributeIds.Description, ua.DataValue(
                        ua.Variant(ua.LocalizedText(spec.description),
                                   ua.VariantType.LocalizedText)))
                self.nodes[ns][spec.name] = nid
                if spec.writable:
                    await server.get_node(nid).set_writable(True)
                    self._writable[nid] = (ns, spec.name)
            out = ua.Argument(Name='Message', DataType=ua.NodeId(ua.ObjectIds.String),
                              ValueRank=-1, Description=ua.LocalizedText('what was cleared'))
            await obj.add_method(ua.NodeId(f'{bname}.{sp.RESET_TRIP}', idx),
                                 ua.QualifiedName(sp.RESET_TRIP, idx),
                                 functools.partial(self._reset_trip, ns), [], [out])
        # every alarm event is raised from the Server object (a DCS alarm list subscribes
        # there) and from its circuit's object; one generator per (type, emitter), a
        # fresh copy of its event per trigger (asyncua keeps a retained condition's event
        # object for ConditionRefresh)
        emitters = [ua.NodeId(ua.ObjectIds.Server)] + list(self.objects.values())
        for etype in sorted({a.event_type for a in sp.ALARMS}):
            for emitter in emitters:
                gen = await server.get_event_generator(getattr(ua.ObjectIds, etype), emitter)
                self._events[(etype, emitter)] = (gen, copy.copy(gen.event))

    async def _analog_item(self, server, parent, nid, idx, spec):
        item = ua.AddNodesItem()
        item.RequestedNewNodeId = nid
        item.BrowseName = ua.QualifiedName(spec.name, idx)
        item.NodeClass = ua.NodeClass.Variable
        item.ParentNodeId = parent.nodeid
        item.ReferenceTypeId = ua.NodeId(ua.ObjectIds.HasComponent)
        item.TypeDefinition = ua.NodeId(ua.ObjectIds.AnalogItemType)
        attrs = ua.VariableAttributes()
        attrs.DisplayName = ua.LocalizedText(spec.name)
        attrs.Description = ua.LocalizedText(spec.description)
        attrs.DataType = ua.NodeId(ua.ObjectIds.Double)
        attrs.Value = ua.Variant(float('nan'), ua.VariantType.Double)
        attrs.ValueRank = ua.ValueRank.Scalar
        attrs.AccessLevel = ua.AccessLevel.CurrentRead.mask
        attrs.UserAccessLevel = ua.AccessLevel.CurrentRead.mask
        attrs.MinimumSamplingInterval = 0.0
        item.NodeAttributes = attrs
        res = await server.iserver.isession.add_nodes([item])
        res[0].StatusCode.check()
        var = server.get_node(nid)
        code, display, desc = sp.UNITS[spec.unit]
        eu = ua.EUInformation(NamespaceUri=sp.UNECE_NAMESPACE, UnitId=sp.unece_unit_id(code),
                              DisplayName=ua.LocalizedText(display),
                              Description=ua.LocalizedText(desc))
        await var.add_property(ua.NodeId(f'{nid.Identifier}.EngineeringUnits', idx),
                               ua.QualifiedName('EngineeringUnits', 0),
                               ua.Variant(eu, ua.VariantType.ExtensionObject),
                               datatype=ua.NodeId(ua.ObjectIds.EUInformation))
        lo, hi = self.ranges[spec.eu_range]
        await var.add_property(ua.NodeId(f'{nid.Identifier}.EURange', idx),
                               ua.QualifiedName('EURange', 0),
                               ua.Variant(ua.Range(Low=float(lo), High=float(hi)),
                                          ua.VariantType.ExtensionObject),
                               datatype=ua.NodeId(ua.ObjectIds.Range))
        return var

    # --- values and alarms from ROS (any thread) -------------------------------------
    def publish(self, circuit, values, wall_s):
        """Set the circuit's variables (SourceTimestamp: ``wall_s``, the sample's wall time)."""
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._write_values, circuit, dict(values), wall_s)

    def publish_state(self, circuit, state, sim_s, wall_s):
        """Values and alarm events of one controller state."""
        values = sp.values_of_state(state)
        values['SimTime'] = float(sim_s)
        transitions = self._trackers[circuit].update(state) if circuit in self._trackers else []
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._write_values, circuit, values, wall_s)
            for t in transitions:
                asyncio.run_coroutine_threadsafe(self._fire(circuit, t, wall_s, state),
                                                 self._loop)

    def _write_values(self, circuit, values, wall_s):
        if self.server is None:
            return
        stamp = datetime.datetime.fromtimestamp(wall_s, datetime.timezone.utc)
        now = datetime.datetime.now(datetime.timezone.utc)
        nodes = self.nodes.get(circuit, {})
        writes = [(nodes[name], ua.DataValue(ua.Variant(value, _VARIANT[_KINDS[name]]),
                                             SourceTimestamp=stamp, ServerTimestamp=now))
                  for name, value in values.items() if name in nodes]
        if writes:
            self._loop.create_task(self._store(writes))

    async def _store(self, writes):
        aspace = self.server.iserver.aspace if self.server is not None else None
        if aspace is None:
            return
        for nid, dv in writes:
            await aspace.write_attribute_value(nid, ua.AttributeIds.Value, dv)

    async def _fire(self, circuit, transition, wall_s, state):
        a = transition.alarm
        bname = sp.circuit_browse_name(circuit)
        when = datetime.datetime.fromtimestamp(wall_s, datetime.timezone.utc)
        # the circuit's object first, the Server object last: the retained copy that
        # ConditionRefresh sends is the Server's
        for emitter in (self.objects[circuit], ua.NodeId(ua.ObjectIds.Server)):
            gen, template = self._events[(a.event_type, emitter)]
            ev = gen.event = copy.copy(template)
            ev.SourceNode = self.objects[circuit]
            ev.SourceName = bname
            ev.Severity = a.severity
            ev.ConditionName = a.name
            ev.NodeId = ua.NodeId(f'{bname}.{a.name}', self.objects[circuit].NamespaceIndex)
            ev.Retain = transition.active
            ev.ActiveState = ua.LocalizedText('Active' if transition.active else 'Inactive')
            setattr(ev, 'ActiveState/Id', transition.active)
            setattr(ev, 'EnabledState/Id', True)
            ev.EnabledState = ua.LocalizedText('Enabled')
            if a.limit_state and hasattr(ev, 'HighLimit'):
                ev.HighLimit = float(getattr(state, 'high_alarm_limit_c', float('nan')))
                ev.LowLimit = float(getattr(state, 'low_alarm_limit_c', float('nan')))
            await gen.trigger(when, f'{bname}: {transition.message}')

    # --- writes and calls from clients (loop thread) ---------------------------------
    def _role(self, user):
        if user is None:
            return None
        if user.name is None:
            return us.OPERATOR if self.allow_anonymous else None
        entry = self.users.get(user.name)
        return entry[0] if entry else None

    async def _write(self, original, params, user):
        if user.role == UserRole.Admin:      # the server's own session
            return await original(params, user)
        out = []
        for wv in params.NodesToWrite:
            target = self._writable.get(wv.NodeId)
            if target is None or wv.AttributeId != ua.AttributeIds.Value:
                out += await original(ua.WriteParameters(NodesToWrite=[wv]), user)
            else:
                out.append(await self._client_write(target, wv, user))
        return out

    def _refuse(self, circuit, who, what, reason, status):
        text = f'{what} by {who} refused: {reason}'
        self.log('warn', f'{sp.circuit_browse_name(circuit)}: {text}')
        self._write_values(circuit, {'LastError': text}, time.time())
        return ua.StatusCode(getattr(ua.StatusCodes, status))

    async def _client_write(self, target, wv, user):
        circuit, name = target
        who = user.name or 'anonymous'
        value = wv.Value.Value.Value if wv.Value and wv.Value.Value else None
        what = f'write {name} = {value!r}'
        if not us.may(self._role(user), 'write'):
            self.refused_writes += 1
            return self._refuse(circuit, who, what, 'role viewer may not write',
                                'BadUserAccessDenied')
        reason = sp.check_write_value(name, value)
        if reason is None:
            try:
                fut = self.backend.write_parameter(circuit, sp.WRITE_PARAMETERS[name],
                                                   sp.parameter_value(name, value))
                ok, reason = await asyncio.wait_for(asyncio.wrap_future(fut),
                                                    self.request_timeout_s)
            except asyncio.TimeoutError:
                ok, reason = False, f'no answer within {self.request_timeout_s:g} s'
            except Exception as exc:  # noqa: BLE001 - the reason goes to the client's log
                ok, reason = False, str(exc) or type(exc).__name__
            if ok:
                self.log('info', f'{sp.circuit_browse_name(circuit)}: {what} by {who}')
                self._write_values(circuit, {name: sp.parameter_value(name, value)}, time.time())
                return ua.StatusCode(ua.StatusCodes.Good)
        self.refused_writes += 1
        return self._refuse(circuit, who, what, reason, sp.status_for_rejection(reason))

    async def _reset_trip(self, circuit, parent=None, *args):
        user = CURRENT_USER.get()
        who = (user.name if user is not None else None) or 'anonymous'
        if not us.may(self._role(user), 'call'):
            self.refused_calls += 1
            return self._refuse(circuit, who, 'ResetTrip', 'role viewer may not call',
                                'BadUserAccessDenied')
        try:
            fut = self.backend.reset_trip(circuit, f'OPC UA ResetTrip by {who}')
            ok, message = await asyncio.wait_for(asyncio.wrap_future(fut),
                                                 self.request_timeout_s)
        except asyncio.TimeoutError:
            ok, message = False, f'no answer within {self.request_timeout_s:g} s'
        except Exception as exc:  # noqa: BLE001
            ok, message = False, str(exc) or type(exc).__name__
        if not ok:
            self.refused_calls += 1
            status = sp.status_for_rejection(message)
            return self._refuse(circuit, who, 'ResetTrip', message,
                                'BadInvalidState' if status == 'BadInvalidArgument' else status)
        self.log('info', f'{sp.circuit_browse_name(circuit)}: ResetTrip by {who}: {message}')
        return [ua.Variant(message, ua.VariantType.String)]

    def login_refused(self, who, why):
        self.log('warn', f'login of {who} refused ({why}); {self.throttle.failed_total} '
                         'failed logins so far')


def _free_port(host):
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]
