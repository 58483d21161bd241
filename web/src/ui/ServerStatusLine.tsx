import { useEffect, useState } from 'react';
import { CHECKING, fetchServerStatus, type ServerStatus } from '../api/serverStatus';

/** One line saying whether the server answers; checked once when shown. */
export function ServerStatusLine() {
  const [status, setStatus] = useState<ServerStatus>(CHECKING);
  useEffect(() => {
    const abort = new AbortController();
    fetchServerStatus(abort.signal).then(setStatus, () => {
      /* aborted: the component is gone */
    });
    return () => abort.abort();
  }, []);
  return (
    <p
      className={`server-status server-status--${status.state}`}
      role="status"
      data-testid="server-status"
    >
      <span className="server-status__dot" aria-hidden="true" />
      {status.text}
      {status.state === 'ok' && status.version ? (
        <span className="server-status__version"> (accmocap {status.version})</span>
      ) : null}
    </p>
  );
}
