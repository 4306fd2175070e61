"""pytest plugin (-p hide_native): makes `import vem_native` fail, as on a machine without the
native module, so a test run exercises the numpy fallback behind the same API."""
import sys

sys.modules["vem_native"] = None
