# openapi-python-client settings for the daemon's client (scripts/python-client.sh).
project_name_override: ankle-hil-client
package_name_override: ankle_hil_client
post_hooks:
  - "ruff check . --fix-only --quiet"
  - "ruff format . --quiet"
