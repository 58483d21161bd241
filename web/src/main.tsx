import { StrictMode } from 'react';
import { createRoot } from 'react-dom/client';
import { RouterProvider } from 'react-router-dom';
import { adoptWorkspaceFromPath, ensureWorkspace } from './api/workspace';
import { createAppRouter } from './ui/App';
import './ui/app.css';
import './ui/kit/kit.css';

const root = document.getElementById('root');
if (!root) throw new Error('index.html has no #root element');

// A workspace link (/w/<token>) joins that workspace (if the server knows it); the first start
// makes a new one. The pages render either way: an unreachable server is reported by each page.
void adoptWorkspaceFromPath(window.location.pathname)
  .then((next) => {
    if (next) window.history.replaceState(null, '', next);
  })
  .then(() => ensureWorkspace())
  .catch(() => undefined)
  .then(() =>
    createRoot(root).render(
      <StrictMode>
        <RouterProvider router={createAppRouter()} />
      </StrictMode>,
    ),
  );
