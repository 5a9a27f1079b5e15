"""Uploaded vehicle definitions: size-limited, checked, loaded through the vehicle-folder reader.

The user downloads the chosen architecture's vehicle definition folder as a zip (one Excel
workbook per component, spec §3.3), edits workbooks in Excel and uploads either

* the whole folder again as a ``.zip``, or
* one or more edited workbooks (``body.xlsx``, ``battery.xlsx``...): they replace the
  same-named workbooks of the current vehicle folder, the others are kept.

Every upload is checked before anything is read: its size (:data:`MAX_FILE_BYTES`), its
type (name ending and the zip signature every ``.xlsx`` file starts with), the names of the
workbooks, and for a zip the number of members, their total unpacked size and their paths
(only plain file names are used; a member's folders are dropped, so nothing is written
outside a fresh temporary folder). The workbooks are then read by
``bevtarget.io.vehicle_folder.load_vehicle_folder`` in that temporary folder, which checks
every cell against the vehicle schema. Any problem raises ``InputError`` with one plain
line per problem, and nothing of the study changes.
"""

from __future__ import annotations

import difflib
import io
import shutil
import tempfile
import zipfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

from bevtarget import safe_files
from bevtarget.errors import InputError
from bevtarget.vehicle.schema import Vehicle

#: largest accepted upload per file [bytes] (the launcher also sets Streamlit's server.maxUploadSize)
MAX_UPLOAD_MB = 20
MAX_FILE_BYTES = MAX_UPLOAD_MB * 1024 * 1024
#: a zip of a vehicle folder holds about 10 workbooks; these caps stop zip bombs
MAX_ZIP_MEMBERS = 64
MAX_UNZIPPED_BYTES = 100 * 1024 * 1024
ZIP_MAGIC = b"PK\x03\x04"
ACCEPTED_TYPES = ("xlsx", "zip", "yaml", "yml")


@dataclass(frozen=True)
class Upload:
    """One uploaded file: the name the browser sent and its bytes."""

    name: str
    data: bytes


@dataclass(frozen=True)
class LoadedUpload:
    """A vehicle read from uploads, and which workbooks came from the upload."""

    vehicle: Vehicle
    replaced: tuple[str, ...]
    kind: str  # "zip", "workbooks" or "yaml"


def workbook_names() -> tuple[str, ...]:
    """File names of a vehicle definition folder (vehicle.xlsx first)."""
    from bevtarget.io.vehicle_folder import VEHICLE_BOOK, WORKBOOKS

    return (VEHICLE_BOOK, *(w.file for w in WORKBOOKS))


def _base_name(name: str) -> str:
    """The last part of a path sent by a browser or stored in a zip (either separator)."""
    return PureWindowsPath(PurePosixPath(str(name)).name).name.strip()


def _ext(name: str) -> str:
    return name.rsplit(".", 1)[-1].lower() if "." in name else ""


def check_upload(up: Upload) -> list[str]:
    """Problems with one upload before it is opened (size, type, signature); empty if fine."""
    name = _base_name(up.name) or "(no name)"
    ext = _ext(name)
    size = len(up.data)
    if ext not in ACCEPTED_TYPES:
        what = f"wrong file type '.{ext}'" if ext else "no file type"
        return [f"{name}: {what}; upload Excel workbooks (.xlsx) of the vehicle folder, the folder as a .zip, "
                "or a vehicle .yaml file"]
    if size == 0:
        return [f"{name}: the file is empty"]
    if size > MAX_FILE_BYTES:
        return [f"{name}: {size / 1024 / 1024:.1f} MB is larger than the {MAX_UPLOAD_MB} MB allowed"]
    if ext in ("xlsx", "zip") and not up.data.startswith(ZIP_MAGIC):
        what = "an Excel workbook" if ext == "xlsx" else "a zip archive"
        return [f"{name}: not {what} (its content does not start like one; was it renamed from another "
                "file type, or damaged while saving?)"]
    return []


def _unzip(up: Upload) -> dict[str, bytes]:
    """Workbooks of a zip by plain file name (folders inside the zip are dropped)."""
    name = _base_name(up.name)
    try:
        zf = zipfile.ZipFile(io.BytesIO(up.data))
    except (zipfile.BadZipFile, OSError) as exc:
        raise InputError([f"{name}: cannot be opened as a zip archive ({exc})"]) from None
    with zf:
        infos = [i for i in zf.infolist() if not i.is_dir()]
        if len(infos) > MAX_ZIP_MEMBERS:
            raise InputError([f"{name}: holds {len(infos)} files; a vehicle folder has about 10 "
                              f"(at most {MAX_ZIP_MEMBERS} accepted)"])
        for i in infos:
            if i.file_size > safe_files.MAX_XLSX_BYTES:
                raise InputError([f"{name}: {_base_name(i.filename)} unpacks to {i.file_size / 1024 / 1024:.0f} MB, "
                                  f"more than the {safe_files.MAX_XLSX_BYTES // 1024 // 1024} MB allowed per file"])
        total = sum(i.file_size for i in infos)
        if total > MAX_UNZIPPED_BYTES:
            raise InputError([f"{name}: unpacks to {total / 1024 / 1024:.0f} MB, more than the "
                              f"{MAX_UNZIPPED_BYTES // 1024 // 1024} MB allowed"])
        out: dict[str, bytes] = {}
        problems: list[str] = []
        for info in infos:
            base = _base_name(info.filename)
            if not base or base.startswith((".", "~$")) or "__MACOSX" in info.filename:
                continue  # hidden files, Excel lock files, macOS resource forks
            if _ext(base) != "xlsx":
                continue  # e.g. a readme next to the workbooks
            if base in out:
                problems.append(f"{name}: holds two files named {base} (in different folders); keep one")
                continue
            try:
                data = zf.read(info)
            except (zipfile.BadZipFile, OSError, RuntimeError, EOFError, zlib.error,
                    NotImplementedError) as exc:  # CRC error, encrypted member, unknown compression
                problems.append(f"{name}: {base} cannot be unpacked ({exc})")
                continue
            out[base] = data
    if problems:
        raise InputError(problems)
    if not out:
        raise InputError([f"{name}: holds no Excel workbooks (.xlsx); zip the vehicle folder with its workbooks"])
    return out


def _check_names(books: dict[str, bytes], source: str) -> None:
    valid = workbook_names()
    problems = []
    for b in books:
        if b not in valid:
            close = difflib.get_close_matches(b, valid, n=1, cutoff=0.6)
            problems.append(f"{source}: '{b}' is not a workbook of a vehicle folder"
                            + (f"; did you mean '{close[0]}'?" if close else f" ({', '.join(valid)})"))
    for b, data in books.items():
        if not data.startswith(ZIP_MAGIC):
            problems.append(f"{source}: {b} is not an Excel workbook (damaged or another file type renamed .xlsx)")
            continue
        try:  # zip bomb, XML entities, huge dimension, formulas without values: refused before openpyxl
            safe_files.check_xlsx(data, b)
        except InputError as exc:
            problems.extend(exc.problems)
    if problems:
        raise InputError(problems)


def _plain(lines: Sequence[str], tmp: Path) -> list[str]:
    """Messages without the temporary folder's path (the user never saw it)."""
    t = str(tmp)
    return [line.replace(t + "/", "").replace(t, "the uploaded vehicle folder") for line in lines]


def load_uploads(uploads: Sequence[Upload], current_folder: Path | None = None) -> LoadedUpload:
    """The vehicle defined by ``uploads`` (checked; see the module docstring).

    Parameters
    ----------
    uploads : sequence of Upload
        A zip of a vehicle folder, edited workbooks, or one vehicle YAML file.
    current_folder : Path, optional
        The study's vehicle folder: workbooks not uploaded are taken from here.

    Raises
    ------
    InputError
        One plain line per problem; nothing is changed.
    """
    ups = list(uploads)
    if not ups:
        raise InputError(["no file uploaded"])
    problems = [p for up in ups for p in check_upload(up)]
    if problems:
        raise InputError(problems)
    exts = [_ext(_base_name(u.name)) for u in ups]
    if any(e in ("yaml", "yml") for e in exts):
        if len(ups) != 1:
            raise InputError(["upload one vehicle .yaml file on its own (not together with workbooks)"])
        v = _load_yaml(ups[0])
        _check_compiles(v)
        return LoadedUpload(v, (_base_name(ups[0].name),), "yaml")
    books: dict[str, bytes] = {}
    kind = "workbooks"
    for up, e in zip(ups, exts, strict=True):
        if e == "zip":
            kind = "zip"
            got = _unzip(up)
            _check_names(got, _base_name(up.name))
            books.update(got)
        else:
            books[_base_name(up.name)] = up.data
    _check_names(books, "upload")
    from bevtarget.io.vehicle_folder import VEHICLE_BOOK, load_vehicle_folder

    with tempfile.TemporaryDirectory(prefix="bevtarget-upload-") as td:
        tmp = Path(td) / "vehicle"
        tmp.mkdir()
        if current_folder is not None and Path(current_folder).is_dir():
            for name in workbook_names():
                src = Path(current_folder) / name
                if src.is_file() and name not in books:
                    shutil.copyfile(src, tmp / name)
        if not (tmp / VEHICLE_BOOK).is_file() and VEHICLE_BOOK not in books:
            raise InputError([f"there is no vehicle folder to put these workbooks into yet: upload the whole "
                              f"folder as a .zip (it must hold {VEHICLE_BOOK})"])
        for name, data in books.items():
            (tmp / name).write_bytes(data)
        try:
            v = load_vehicle_folder(tmp)
        except InputError as exc:
            raise InputError(_plain(exc.problems, tmp)) from None
    _check_compiles(v)
    return LoadedUpload(v, tuple(sorted(books)), kind)


def _check_compiles(v: Vehicle) -> None:
    """What the schema cannot see (a tire size, a motor's base speed) is found by compiling."""
    from bevtarget.sim.compile import compile_vehicle

    try:
        compile_vehicle(v)
    except InputError as exc:
        raise InputError([f"the uploaded vehicle cannot be simulated: {p}" for p in exc.problems]) from None


def _load_yaml(up: Upload) -> Vehicle:
    from bevtarget.vehicle.load import parse_vehicle

    name = _base_name(up.name)
    if len(up.data) > safe_files.MAX_TEXT_BYTES:
        raise InputError([f"{name}: larger than the {safe_files.MAX_TEXT_BYTES // 1024 // 1024} MB allowed for a "
                          "vehicle .yaml file"])
    # duplicate keys, nesting depth and alias bombs refused; maps must be inline (no folder to read CSVs from)
    data = safe_files.load_yaml(safe_files.decode_text(up.data, name), name)
    return parse_vehicle(data, name)


def folder_zip(folder: Path) -> bytes:
    """The workbooks of a vehicle folder as a zip (files at the top level, ready to re-upload)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in workbook_names():
            p = Path(folder) / name
            if p.is_file():
                zf.write(p, arcname=name)
    return buf.getvalue()


def files_zip(files: Sequence[Path], root: Path) -> bytes:
    """Files (under ``root``) as a zip, paths relative to ``root``."""
    buf = io.BytesIO()
    root = Path(root).resolve()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in files:
            p = Path(f).resolve()
            if p.is_file() and p.is_relative_to(root):
                zf.write(p, arcname=str(p.relative_to(root)))
    return buf.getvalue()
